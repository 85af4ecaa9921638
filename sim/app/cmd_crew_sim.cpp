// `insole crew-sim N -o DIR`: N simulated responders walking the same site, each with its own gait,
// boards and start time; one raw recording per wearer and foot (as `insole sim`), and the crew's
// bus as the boards would send it (pose 50 Hz, steps, health 1 Hz on the per-wearer channels of
// docs/protocol.md#identity) merged into one LCM log, DIR/crew.lcmlog, plus DIR/crew.json.
#include "cli.hpp"
#include "commands.hpp"
#include "config_json.hpp"
#include "lcm_publisher.hpp"
#include "replay_driver.hpp"

#include "insole/nav/navigator.hpp"
#include "insole/protocol/channels.hpp"
#include "insole/recording/recording.hpp"
#include "insole/recording/trajectory_csv.hpp"
#include "insole/world/board.hpp"
#include "insole/world/error.hpp"
#include "insole/world/faults.hpp"
#include "insole/world/scenario.hpp"
#include "insole/world/simulate.hpp"

#include <insole/recording_info_t.hpp>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <queue>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace insole::cli {
namespace {

const char kHelp[] = R"(usage: insole crew-sim N -o DIR [--scenario NAME] [--seed S] [--incident] [--feet 1|2]
                      [--pose-hz HZ] [--method NAME] [--jobs J]

Simulate a crew of N responders (1..200) walking the same site and write, in DIR:
  wNN_L.lcm, wNN_R.lcm        one raw recording per wearer and foot (as 'insole sim'; replay them
                              with 'insole replay'), and wNN_F_truth.csv, the exact trajectory
  crew.lcmlog                 the crew's bus as the boards would send it, for lcm-logplayer:
                              INSOLE_POSE (--pose-hz, default 50), INSOLE_STEP, INSOLE_HEALTH (1 Hz)
                              of every wearer and foot on the per-wearer channels (INSOLE_POSE/7/L,
                              docs/protocol.md#identity), with the wearer's id, name and foot in
                              each message; event times on one crew clock; first event INSOLE_INFO
                              (recording_info_t) with the manifest below as its json
  crew.json                   the manifest: per wearer the name, gait, start time, seeds, foot
                              offsets and files; with --incident, who and when (below)
Each wearer gets a walking speed of 4.2..5.8 km/h and a stride of 0.9..1.1 x the scenario's,
a start time 0..30 s after the first, and boards of their own (every foot its own simulator
seed: gait jitter, sensor errors, bias walks). The simulator models one foot, so each foot is
its own walk of the same path; the crew log's positions are in the site frame (NED from the
site's start point), the navigator's output plus the foot's start point 0.10 m left or right
of the path's start. The log covers the time every wearer is walking: it ends at the earliest
end of a wearer's walk (so no wearer stops sending before the others).

  N                 number of wearers (ids 1..N, names from a fixed list)
  -o, --output DIR  output folder (created)
  --scenario NAME   the site's walk (default office), a name in sim/scenarios or a .json path
  --seed S          crew seed (default 1): gaits, start times and every board seed derive from it
  --incident        (N >= 3) wearer 2 lies still for 40 s (no motion at all, both feet) from the
                    first stance after 120 s of walking (25 % of a shorter walk); wearer 3
                    walks away: the scenario's first heading is held as one straight line
                    instead of the path. crew.json "incident" gives
                    the still interval and when wearer 3 is first 30 / 50 / 100 m from every
                    other wearer (from the truth trajectories, crew clock); wearers 2 and 3
                    start 2 and 4 s after wearer 1, so that both happen inside the log
  --feet 1|2        feet per wearer (default 2; 1: the left foot only)
  --pose-hz HZ      INSOLE_POSE rate on each board's clock (default 50, the board's rate)
  --method NAME     heading aid of the boards' navigators: zupt, qsf, iqsf, proposed
                    (default proposed)
  --jobs J          simulate and navigate J walks at once (default 2)
)";

// Display names (<= 31 bytes), in id order; beyond the list "Responder NN".
const char* const kNames[] = {"Alvarez", "Baker", "Chen", "Dubois", "Eriksen", "Fischer", "Garcia", "Haddad",
                              "Ivanova", "Jansen", "Kowalski", "Lopez", "Moreau", "Nakamura", "Okafor", "Petrov",
                              "Quinn", "Rossi", "Schmidt", "Tanaka", "Usman", "Varga", "Weber", "Xu",
                              "Yilmaz", "Zimmer", "Abebe", "Berg", "Costa", "Dahl", "Evans", "Farah",
                              "Gruber", "Horvat", "Ito", "Jovanovic", "Kim", "Larsen", "Mensah", "Novak"};

std::string wearer_name(int id) {
    constexpr int n = static_cast<int>(sizeof kNames / sizeof kNames[0]);
    if (id <= n) return kNames[id - 1];
    char b[32];
    std::snprintf(b, sizeof b, "Responder %d", id);
    return b;
}

constexpr double kFootOffsetM = 0.10;     // each foot's start point left / right of the path
constexpr double kStillS = 40.0;          // --incident: wearer 2's still time
constexpr double kStillAfterS = 120.0;    // ... from the first stance after this walk time

struct FootPlan {
    int wearer = 0;
    protocol::Foot foot = protocol::Foot::Left;
    std::uint64_t seed = 0;
    std::string recording, truth, bus;  // bus: this foot's messages, merged into crew.lcmlog
    std::array<double, 3> offset_ned{};
    world::Scenario scenario;
    world::FaultPlan faults;
    // Results.
    double walk_end_s = 0.0;  // crew clock
    std::uint64_t frames = 0, poses = 0, steps = 0, health = 0;
    int true_steps = 0;
    double distance_m = 0.0;
};

struct WearerPlan {
    int id = 0;
    std::string name, role = "walker";
    double speed_kmh = 0.0, stride_m = 0.0, start_s = 0.0;
};

char foot_char(protocol::Foot f) { return protocol::foot_letter(f); }

std::string stem(int wearer, protocol::Foot f) {
    char b[32];
    std::snprintf(b, sizeof b, "w%02d_%c", wearer, foot_char(f));
    return b;
}

// The path's start direction: the walker's first heading is north for every scenario of
// sim/scenarios (the simulator starts each path heading north).
std::array<double, 3> foot_offset(protocol::Foot f) {
    return {0.0, f == protocol::Foot::Left ? -kFootOffsetM : kFootOffsetM, 0.0};
}

// Simulates one foot, navigates its recording as its board would, and writes the board's bus
// (pose / step / health on its channels, event times on the crew clock) to plan.bus.
void run_foot(FootPlan& plan, const WearerPlan& w, const world::Board& board, double pose_hz,
              std::uint32_t method) {
    world::SimOptions so;
    so.seed = plan.seed;
    so.recording_path = plan.recording;
    so.truth_path = plan.truth;
    so.faults = plan.faults;
    const world::SimSummary s = world::simulate(plan.scenario, board, so);
    plan.frames = s.frames;
    plan.true_steps = s.steps;
    plan.distance_m = s.distance_m;
    plan.walk_end_s = w.start_s + s.duration_s;

    recording::RecordingReader reader(plan.recording);
    nav::NavConfig cfg;
    config::apply_recording_noise(reader.info().json, plan.recording + ": INSOLE_INFO json", cfg);
    cfg.mag.method = method;
    nav::Navigator<double> navigator(cfg, reader.info().nominal_rate_hz);
    RawFusion<double> fusion(reader.info().json, plan.recording + ": INSOLE_INFO json", reader.info().nominal_rate_hz);

    lcm::LCM bus("memq://");
    if (!bus.good()) throw std::runtime_error("cannot open the in-process LCM bus (memq://)");
    lcm::LogFile out(plan.bus, "w");
    if (!out.good()) throw std::runtime_error(plan.bus + ": cannot write");
    const std::int64_t start_us = static_cast<std::int64_t>(std::llround(w.start_s * 1e6));
    std::int64_t event_us = 0;
    struct Capture {
        lcm::LogFile* out;
        std::int64_t* event_us;
        std::uint64_t events = 0;
        void on(const lcm::ReceiveBuffer* rb, const std::string& ch) {
            lcm::LogEvent e{};
            e.timestamp = *event_us;
            e.channel = ch;
            e.datalen = static_cast<std::int32_t>(rb->data_size);
            e.data = rb->data;
            if (out->writeEvent(&e) != 0) throw std::runtime_error("cannot write an event to the foot's bus log");
            ++events;
        }
    } cap{&out, &event_us};
    bus.subscribe(".*", &Capture::on, &cap);

    PublishOptions po;
    po.pose_hz = pose_hz;
    po.detector = false;
    LcmPublisher pub(bus, po);
    protocol::WearerIdentity id;
    id.id = static_cast<std::uint16_t>(w.id);
    protocol::set_name(id, w.name.data(), w.name.size());
    id.foot = plan.foot;
    pub.set_identity(id);

    recording::Record rec;
    nav::ImuSample<double> in;
    nav::NavOutput<double> o;
    while (reader.next(rec)) {
        std::uint8_t alive = 0;
        if (rec.kind == recording::Record::Kind::Raw) {
            for (int i = 0; i < nav::kArrayImuCount; ++i)
                if (rec.raw.imu_status[i] & nav::kImuAlive) alive = static_cast<std::uint8_t>(alive | (1u << i));
            if (!fusion.fuse(rec.raw, in)) continue;
        } else {
            in = to_nav_sample<double>(rec.imu.imu);
        }
        if (!navigator.process(in, o)) continue;
        for (int k = 0; k < 3; ++k) o.pos[k] += plan.offset_ned[static_cast<std::size_t>(k)];
        event_us = start_us + o.t_us;
        const nav::FusionHealth* fh = fusion.fusion() ? &fusion.fusion()->health() : nullptr;
        pub.on_output(o, navigator.health(), alive, fh ? fh->excluded : 0, fh);
        while (bus.handleTimeout(0) > 0) {
        }
    }
    if (!reader.report().damage.empty()) throw std::runtime_error(plan.recording + ": " + reader.report().damage);
    plan.poses = pub.counts().pose;
    plan.steps = pub.counts().step;
    plan.health = pub.counts().health;
    if (pub.counts().failed) throw std::runtime_error(plan.bus + ": " + pub.summary());
}

// Merges the feet's bus logs by event time into `path`, up to `end_us`; returns events written.
std::uint64_t merge_logs(const std::vector<FootPlan>& feet, const std::string& path, std::int64_t end_us,
                         const std::string& info_json) {
    lcm::LogFile out(path, "w");
    if (!out.good()) throw std::runtime_error(path + ": cannot write");
    insole::recording_info_t info{};
    info.json = info_json;
    std::vector<std::uint8_t> buf(static_cast<std::size_t>(info.getEncodedSize()));
    info.encode(buf.data(), 0, static_cast<int>(buf.size()));
    lcm::LogEvent ie{};
    ie.timestamp = 0;
    ie.channel = protocol::channel::kInfo;
    ie.datalen = static_cast<std::int32_t>(buf.size());
    ie.data = buf.data();
    out.writeEvent(&ie);
    std::uint64_t n = 1;

    std::vector<std::unique_ptr<lcm::LogFile>> in;
    std::vector<const lcm::LogEvent*> head;
    using Item = std::pair<std::int64_t, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
    for (const FootPlan& f : feet) {
        in.push_back(std::make_unique<lcm::LogFile>(f.bus, "r"));
        if (!in.back()->good()) throw std::runtime_error(f.bus + ": cannot read");
        head.push_back(in.back()->readNextEvent());
        if (head.back()) q.emplace(head.back()->timestamp, head.size() - 1);
    }
    while (!q.empty()) {
        const std::size_t i = q.top().second;
        q.pop();
        lcm::LogEvent e = *head[i];
        if (e.timestamp > end_us) continue;  // this foot is past the crew log's end
        if (out.writeEvent(&e) != 0) throw std::runtime_error(path + ": write failed");
        ++n;
        head[i] = in[i]->readNextEvent();
        if (head[i]) q.emplace(head[i]->timestamp, i);
    }
    return n;
}

// Truth positions (site frame) at 1 Hz on the crew clock, from a truth CSV.
struct Track {
    double start_s = 0.0;
    std::vector<recording::TrajectoryRow> rows;  // every 400th row
};

Track read_track(const FootPlan& f, double start_s) {
    Track t;
    t.start_s = start_s;
    const auto rows = recording::read_trajectory_csv(f.truth);
    for (std::size_t i = 0; i < rows.size(); i += 400) {
        auto r = rows[i];
        for (int k = 0; k < 3; ++k) r.pos_m[static_cast<std::size_t>(k)] += f.offset_ned[static_cast<std::size_t>(k)];
        t.rows.push_back(r);
    }
    return t;
}

// Position of the track at crew time `t` (nearest 1 Hz row); false before its start or after its end.
bool at(const Track& tr, double t, std::array<double, 3>& p) {
    const double local = t - tr.start_s;
    if (local < 0.0 || tr.rows.empty()) return false;
    const auto i = static_cast<std::size_t>(std::llround(local));
    if (i >= tr.rows.size()) return false;
    p = tr.rows[i].pos_m;
    return true;
}

// The still interval of a foot's truth: the longest run of zero velocity (crew clock).
std::pair<double, double> longest_still(const FootPlan& f, double start_s) {
    const auto rows = recording::read_trajectory_csv(f.truth);
    double best0 = 0.0, best1 = 0.0, run0 = -1.0;
    for (const auto& r : rows) {
        const bool still = std::abs(r.vel_m_s[0]) + std::abs(r.vel_m_s[1]) + std::abs(r.vel_m_s[2]) < 1e-9;
        if (still && run0 < 0.0) run0 = r.t_s;
        if (!still && run0 >= 0.0) {
            if (r.t_s - run0 > best1 - best0) best0 = run0, best1 = r.t_s;
            run0 = -1.0;
        }
    }
    return {start_s + best0, start_s + best1};
}

}  // namespace

int run_crew_sim(const Args& argv) {
    const cli::ParsedArgs args = cli::parse_args(
        argv, {{"--output", true, "-o"}, {"--scenario", true}, {"--seed", true}, {"--incident"}, {"--feet", true},
               {"--pose-hz", true}, {"--method", true}, {"--jobs", true}});
    if (args.help) {
        std::fputs(kHelp, stdout);
        return cli::kExitOk;
    }
    cli::expect_positionals(args, 1, "N");
    const std::string& n_text = args.positional[0];
    std::size_t used = 0;
    int n = 0;
    try {
        n = std::stoi(n_text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != n_text.size() || n < 1 || n > 200) throw cli::UsageError("N '" + n_text + "': expected 1..200 wearers");
    const std::string dir = args.required("--output");
    const std::uint64_t seed = args.count("--seed", 1);
    const bool incident = args.flag("--incident");
    if (incident && n < 3) throw cli::UsageError("--incident needs N >= 3 (wearer 2 lies still, wearer 3 walks away)");
    const std::uint64_t feet_n = args.count("--feet", 2);
    if (feet_n != 1 && feet_n != 2) throw cli::UsageError("--feet must be 1 or 2");
    const double pose_hz = args.number("--pose-hz", 50.0);
    if (!(pose_hz > 0.0 && pose_hz <= 400.0)) throw cli::UsageError("--pose-hz must be in (0, 400]");
    const std::string method_name = args.value("--method").value_or("proposed");
    const std::uint32_t method = cli::heading_method(method_name);
    const std::uint64_t jobs = args.count("--jobs", 2);
    if (jobs < 1 || jobs > 64) throw cli::UsageError("--jobs must be in 1..64");

    const std::string scenario_name = args.value("--scenario").value_or("office");
    const world::Scenario site = world::load_scenario(scenario_name);
    const world::Board board = world::load_board(world::kDefaultBoard);
    std::filesystem::create_directories(dir);

    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 17);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    std::vector<WearerPlan> wearers;
    std::vector<FootPlan> feet;
    for (int id = 1; id <= n; ++id) {
        WearerPlan w;
        w.id = id;
        w.name = wearer_name(id);
        w.speed_kmh = 4.2 + 1.6 * u01(rng);
        w.stride_m = site.gait.stride_length_m * (0.9 + 0.2 * u01(rng));
        w.start_s = id == 1 ? 0.0 : 30.0 * u01(rng);
        if (incident && (id == 2 || id == 3)) w.start_s = 2.0 * (id - 1);  // with the first: inside the log
        world::Scenario sc = site;
        sc.gait.stride_length_m = w.stride_m;
        sc.gait.stride_period_s = w.stride_m / (w.speed_kmh / 3.6);
        world::FaultPlan faults;
        if (incident && id == 2) {
            w.role = "man_down";
            // From the first stance after 120 s of walking, or after 25 % of a shorter walk.
            const double walk_s = world::walk_length_m(sc) / (w.speed_kmh / 3.6);
            const double after = std::min(kStillAfterS, 0.25 * walk_s) + sc.rest_start_s;
            char spec[64];
            std::snprintf(spec, sizeof spec, "still:%.0f@%.1f", kStillS, after);
            world::add_faults(spec, faults);
        }
        if (incident && id == 3) {
            w.role = "walks_away";
            world::Segment straight;
            straight.kind = world::Segment::Kind::Line;
            straight.length_m = world::walk_length_m(site);
            sc.segments = {straight};
            sc.loops = 1;
            sc.landmarks.clear();
        }
        for (std::uint64_t k = 0; k < feet_n; ++k) {
            FootPlan f;
            f.wearer = id;
            f.foot = k == 0 ? protocol::Foot::Left : protocol::Foot::Right;
            f.seed = seed * 100000 + static_cast<std::uint64_t>(id) * 2 + k;
            const std::string st = stem(id, f.foot);
            f.recording = dir + "/" + st + ".lcm";
            f.truth = dir + "/" + st + "_truth.csv";
            f.bus = dir + "/." + st + "_bus.tmp";
            f.offset_ned = foot_offset(f.foot);
            f.scenario = sc;
            f.faults = faults;
            feet.push_back(std::move(f));
        }
        wearers.push_back(w);
    }

    const auto t0 = std::chrono::steady_clock::now();
    std::atomic<std::size_t> next{0};
    std::mutex err_mu;
    std::string first_error;
    auto worker = [&] {
        for (std::size_t i = next++; i < feet.size(); i = next++) {
            try {
                run_foot(feet[i], wearers[static_cast<std::size_t>(feet[i].wearer - 1)], board, pose_hz, method);
            } catch (const std::exception& e) {
                std::lock_guard<std::mutex> lock(err_mu);
                if (first_error.empty()) first_error = feet[i].recording + ": " + e.what();
            }
        }
    };
    std::vector<std::thread> pool;
    for (std::uint64_t j = 0; j < std::min<std::uint64_t>(jobs, feet.size()); ++j) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    if (!first_error.empty()) throw std::runtime_error(first_error);

    double end_s = 1e300;
    for (const FootPlan& f : feet) end_s = std::min(end_s, f.walk_end_s);
    double latest_start = 0.0;
    for (const WearerPlan& w : wearers) latest_start = std::max(latest_start, w.start_s);

    nlohmann::json man;
    man["format"] = "insole-crew/1";
    man["scenario"] = site.name;
    man["seed"] = seed;
    man["wearers_n"] = n;
    man["feet_per_wearer"] = feet_n;
    man["pose_hz"] = pose_hz;
    man["method"] = method_name;
    man["log"] = "crew.lcmlog";
    man["log_end_s"] = end_s;
    man["all_started_s"] = latest_start;
    man["frame"] = "site NED from the start point of the scenario's path, m; each foot starts 0.10 m left (L) or right (R) "
                   "of it; event times and the *_s figures on the crew clock (s from the first wearer's board start); "
                   "the messages' own t_us on each board's clock (board start = the wearer's start_s)";
    man["channels"] = "INSOLE_POSE/<id>/<L|R>, INSOLE_STEP/<id>/<L|R>, INSOLE_HEALTH/<id>/<L|R> (docs/protocol.md#identity)";
    nlohmann::json jw = nlohmann::json::array();
    for (const WearerPlan& w : wearers) {
        nlohmann::json e;
        e["id"] = w.id;
        e["name"] = w.name;
        e["role"] = w.role;
        e["speed_kmh"] = w.speed_kmh;
        e["stride_m"] = w.stride_m;
        e["start_s"] = w.start_s;
        nlohmann::json jf = nlohmann::json::array();
        for (const FootPlan& f : feet) {
            if (f.wearer != w.id) continue;
            const std::string st = stem(f.wearer, f.foot);
            jf.push_back({{"foot", std::string(1, foot_char(f.foot))}, {"recording", st + ".lcm"},
                          {"truth", st + "_truth.csv"}, {"channel_pose", channel_for(protocol::channel::kPose, [&] {
                               protocol::WearerIdentity i;
                               i.id = static_cast<std::uint16_t>(f.wearer);
                               i.foot = f.foot;
                               return i;
                           }())},
                          {"board_seed", f.seed}, {"start_offset_ned_m", f.offset_ned}, {"walk_end_s", f.walk_end_s},
                          {"true_steps", f.true_steps}, {"distance_m", f.distance_m}, {"poses", f.poses},
                          {"steps", f.steps}, {"health", f.health}});
        }
        e["feet"] = jf;
        jw.push_back(e);
    }
    man["wearers"] = jw;
    if (incident) {
        nlohmann::json inc;
        const FootPlan& down = feet[feet_n * 1];  // wearer 2's left foot
        const auto still = longest_still(down, wearers[1].start_s);
        double still_to = still.second;
        if (feet_n == 2) still_to = std::min(still_to, longest_still(feet[feet_n * 1 + 1], wearers[1].start_s).second);
        double still_from = still.first;
        if (feet_n == 2) still_from = std::max(still_from, longest_still(feet[feet_n * 1 + 1], wearers[1].start_s).first);
        inc["man_down"] = {{"wearer", 2}, {"name", wearers[1].name}, {"still_from_s", still_from}, {"still_to_s", still_to},
                           {"note", "both feet at rest (no motion at all) from still_from_s to still_to_s, crew clock"}};
        std::vector<Track> tracks;
        for (std::size_t i = 0; i < feet.size(); i += feet_n)
            tracks.push_back(read_track(feet[i], wearers[static_cast<std::size_t>(feet[i].wearer - 1)].start_s));
        nlohmann::json away = {{"wearer", 3}, {"name", wearers[2].name}};
        for (double d : {30.0, 50.0, 100.0}) {
            double first = -1.0;
            for (double t = 0.0; t <= end_s && first < 0.0; t += 1.0) {
                std::array<double, 3> p3{}, q{};
                if (!at(tracks[2], t, p3)) continue;
                bool all_far = true, any = false;
                for (std::size_t k = 0; k < tracks.size(); ++k) {
                    if (k == 2 || !at(tracks[k], t, q)) continue;
                    any = true;
                    if (std::hypot(p3[0] - q[0], p3[1] - q[1]) <= d) all_far = false;
                }
                if (any && all_far) first = t;
            }
            away["apart_" + std::to_string(static_cast<int>(d)) + "m_s"] = first < 0.0 ? nlohmann::json() : nlohmann::json(first);
        }
        away["note"] = "first crew time (1 s grid, truth, left feet, horizontal) at which wearer 3 is farther than the "
                       "distance from every other wearer that has started; null: never within the log";
        inc["walks_away"] = away;
        man["incident"] = inc;
    }
    const std::string manifest = man.dump(2);
    {
        std::ofstream f(dir + "/crew.json");
        f << manifest << "\n";
        if (!f) throw std::runtime_error(dir + "/crew.json: cannot write");
    }
    const std::string log = dir + "/crew.lcmlog";
    const std::uint64_t events =
        merge_logs(feet, log, static_cast<std::int64_t>(std::floor(end_s * 1e6)), man.dump());
    for (const FootPlan& f : feet) std::filesystem::remove(f.bus);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr,
                 "insole crew-sim: wrote %s: %d wearers x %llu feet on %s, seed %llu: %zu recordings, %llu events "
                 "over %.1f s (all walking from %.1f s)%s; %.1f s wall\n",
                 log.c_str(), n, static_cast<unsigned long long>(feet_n), site.name.c_str(),
                 static_cast<unsigned long long>(seed), feet.size(), static_cast<unsigned long long>(events), end_s,
                 latest_start, incident ? ", incident: wearer 2 still 40 s, wearer 3 walks away (crew.json)" : "",
                 wall_s);
    return cli::kExitOk;
}

}  // namespace insole::cli
