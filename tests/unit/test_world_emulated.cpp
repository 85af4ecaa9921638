// `insole sim --through-emulator`: the simulator's counts through eight register-level emulators
// and the unchanged hal/mpu9250 driver; nominal agreement with the direct path, SPI and I2C error
// bursts counted, the IMU re-initialised in the background while the other seven carry on.
#include "insole/recording/recording.hpp"
#include "insole/world/error.hpp"
#include "insole/world/faults.hpp"
#include "insole/world/scenario.hpp"
#include "insole/world/simulate.hpp"
#include "recording_fixtures.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace {

using namespace insole::world;
using insole::test::has_substr;
using insole::test::temp_path;

constexpr int kImu = 3;
constexpr double kRate = 400.0;

struct SimRun {
    std::vector<insole::raw_frame_t> frames;
    std::vector<insole::driver_health_t> health;
    SimSummary sum;
    insole::recording::ReadReport report;
};

Scenario short_walk() {
    // 2 s still, 13 m at 5 km/h (about 9.4 s), 1 s still: about 5 000 frames.
    return parse_scenario(R"({"format":"insole-scenario/1","name":"short","rest_start_s":2.0,"rest_end_s":1.0,
        "gait":{"stride_length_m":1.3,"speed_kmh":5},"path":{"segments":[{"type":"line","length_m":13}]}})",
                          "short.json");
}

SimRun simulate_run(const std::string& tag, bool emulated, const std::string& faults = "") {
    SimOptions o;
    o.seed = 3;
    o.recording_path = temp_path(tag + ".lcm");
    o.through_emulator = emulated;
    if (!faults.empty()) add_faults(faults, o.faults);
    SimRun r;
    r.sum = simulate(short_walk(), load_board(kDefaultBoard), o);
    insole::recording::RecordingReader in(o.recording_path);
    insole::recording::Record rec;
    while (in.next(rec))
        if (rec.kind == insole::recording::Record::Kind::Raw) r.frames.push_back(rec.raw);
    r.report = in.report();
    // The health channel, read as an LCM event log like lcm-logplayer would.
    insole::recording::EventLogReader log(o.recording_path);
    insole::recording::Event ev;
    while (log.next(ev)) {
        if (ev.channel != insole::recording::kDriverChannel) continue;
        insole::driver_health_t h;
        EXPECT_EQ(h.decode(ev.data.data(), 0, static_cast<int>(ev.data.size())), static_cast<int>(ev.data.size()));
        r.health.push_back(h);
    }
    return r;
}

bool alive(const insole::raw_frame_t& f, int i) { return (f.imu_status[i] & 0x01) != 0; }
bool mag_fresh(const insole::raw_frame_t& f, int i) { return (f.mag_status[i] & 0x01) != 0; }

TEST(WorldThroughEmulator, NominalDecodesTheSameCountsAsTheDirectPath) {
    const SimRun direct = simulate_run("direct", false), emu = simulate_run("emulated", true);
    ASSERT_GT(direct.frames.size(), 4500u);
    ASSERT_EQ(emu.frames.size(), direct.frames.size());  // every frame produced
    EXPECT_EQ(emu.report.problem_count, 0u);
    EXPECT_EQ(emu.report.unknown_channel_events, 0u);
    EXPECT_GT(emu.sum.driver.init_frames, 0);
    std::size_t differing = 0;
    int fresh_direct[8] = {}, fresh_emu[8] = {};
    std::size_t mag_unmatched = 0;
    for (std::size_t n = 0; n < emu.frames.size(); ++n) {
        const auto& d = direct.frames[n];
        const auto& e = emu.frames[n];
        ASSERT_EQ(e.t_us, d.t_us);
        for (int i = 0; i < 8; ++i) {
            EXPECT_TRUE(alive(e, i)) << "frame " << n << " IMU " << i;
            EXPECT_EQ(e.imu_status[i] & 0x02, 0x02) << "frame " << n << " IMU " << i << ": driver not running";
            for (int a = 0; a < 3; ++a) differing += (e.accel[i][a] != d.accel[i][a]) + (e.gyro[i][a] != d.gyro[i][a]);
            fresh_direct[i] += mag_fresh(d, i);
            if (!mag_fresh(e, i)) continue;
            ++fresh_emu[i];
            // The AK8963 measures the held simulator sample at its own instant; the I2C master
            // fetches it within 4 ms: the value is the direct path's of this or a recent frame.
            bool found = false;
            for (std::size_t j = n >= 8 ? n - 8 : 0; j <= n && !found; ++j) {
                const auto& dj = direct.frames[j];
                found = dj.mag[i][0] == e.mag[i][0] && dj.mag[i][1] == e.mag[i][1] && dj.mag[i][2] == e.mag[i][2];
            }
            mag_unmatched += !found;
        }
    }
    EXPECT_EQ(differing, 0u) << "accel/gyro counts differ from the direct path";
    EXPECT_EQ(mag_unmatched, 0u);
    for (int i = 0; i < 8; ++i) {
        // 100 Hz both ways; the emulated AK8963 oscillators run up to 1 % off.
        EXPECT_NEAR(fresh_emu[i], fresh_direct[i], 0.015 * fresh_direct[i] + 2) << "IMU " << i;
    }
    ASSERT_FALSE(emu.health.empty());
    EXPECT_EQ(emu.health.size(), emu.sum.driver.health_events);
    const auto& last = emu.health.back();
    EXPECT_EQ(last.frame, emu.frames.back().frame);
    for (int i = 0; i < 8; ++i) {
        EXPECT_EQ(last.state[i], 3) << "IMU " << i;  // running
        EXPECT_EQ(last.transfer_errors[i] + last.nacks[i] + last.timeouts[i] + last.reinits[i] + last.dead_frames[i], 0);
        EXPECT_EQ(last.good_frames[i], static_cast<int>(emu.frames.size()));
        EXPECT_LE(last.max_transfers_per_frame[i], 2);
    }
    EXPECT_EQ(emu.sum.driver.imu_frames_missing, 0u);
}

std::string file_text(const std::string& path) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// Final x, y of a trajectory CSV (columns t,x,y,...).
std::pair<double, double> final_xy(const std::string& csv) {
    const std::string text = file_text(csv);
    const std::size_t last = text.find_last_of('\n', text.size() - 2);
    std::stringstream row(text.substr(last + 1));
    std::string t, x, y;
    std::getline(row, t, ',');
    std::getline(row, x, ',');
    std::getline(row, y, ',');
    return {std::atof(x.c_str()), std::atof(y.c_str())};
}

TEST(WorldThroughEmulator, ReplayOfBothPathsAgrees) {
    simulate_run("replay_direct", false);
    simulate_run("replay_emulated", true);
    const auto replay = [](const std::string& tag, const std::string& method) {
        const std::string csv = temp_path(tag + "_" + method + ".csv");
        const std::string cmd = std::string("'") + INSOLE_CLI_PATH + "' replay '" + temp_path(tag + ".lcm") + "' -o '" +
                                csv + "' --method " + method + " --calib identity >/dev/null 2>&1";
        EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
        return csv;
    };
    // Pure ZUPT ignores the magnetometer: the same accel/gyro counts give the same trajectory.
    const std::string zd = replay("replay_direct", "zupt"), ze = replay("replay_emulated", "zupt");
    EXPECT_GT(file_text(zd).size(), 100000u);
    EXPECT_TRUE(file_text(zd) == file_text(ze)) << "pure ZUPT trajectories differ";
    // The heading aid sees the AK8963 samples at the emulated chip's own phase: close, not equal.
    const auto pd = final_xy(replay("replay_direct", "proposed")), pe = final_xy(replay("replay_emulated", "proposed"));
    EXPECT_NEAR(pe.first, pd.first, 0.05);
    EXPECT_NEAR(pe.second, pd.second, 0.05);
    std::printf("[ measured ] proposed final x/y direct %.3f/%.3f, through the emulator %.3f/%.3f m\n", pd.first,
                pd.second, pe.first, pe.second);
}

// First frame index at or after t_s.
std::size_t frame_at(double t_s) { return static_cast<std::size_t>(t_s * kRate + 0.5); }

TEST(WorldThroughEmulator, SpiBurstIsCountedTheImuReinitialisedTheOthersCarryOn) {
    const SimRun r = simulate_run("spiburst", true, "spiburst:3@5:0.1s");
    const SimRun nominal = simulate_run("spiburst_nominal", true);
    ASSERT_EQ(r.frames.size(), nominal.frames.size());  // the frame loop never blocked
    const std::size_t on = frame_at(5.0), off = frame_at(5.1);
    std::size_t back = 0;
    for (std::size_t n = 0; n < r.frames.size(); ++n) {
        for (int i = 0; i < 8; ++i)
            if (i != kImu) {
                ASSERT_TRUE(alive(r.frames[n], i)) << "frame " << n << " IMU " << i;
            }
        if (n < on) {
            ASSERT_TRUE(alive(r.frames[n], kImu)) << n;
        }
        if (n >= on && n < off) {
            ASSERT_FALSE(alive(r.frames[n], kImu)) << n;  // flagged in the first frame
        }
        if (n >= off && back == 0 && alive(r.frames[n], kImu)) back = n;
        if (back != 0) {
            ASSERT_TRUE(alive(r.frames[n], kImu)) << "IMU 3 lost again at frame " << n;
        }
    }
    ASSERT_GT(back, off);
    // Recovery: 50 ms back-off, 100 ms reset wait, the config table and the AK8963 script.
    const double recovery_s = static_cast<double>(back - off) / kRate;
    std::printf("[ measured ] IMU 3 back %.3f s after the 0.1 s SPI burst (%zu frames)\n", recovery_s, back - off);
    EXPECT_LT(recovery_s, 0.5);
    const auto& h = r.health.back();
    EXPECT_EQ(h.state[kImu], 3);
    EXPECT_GT(h.transfer_errors[kImu], 0);
    EXPECT_GT(h.injected_errors[kImu], 0);
    EXPECT_GE(h.reinits[kImu], 1);
    EXPECT_LE(h.max_transfers_per_frame[kImu], 2);
    for (int i = 0; i < 8; ++i)
        if (i != kImu) {
            EXPECT_EQ(h.transfer_errors[i] + h.reinits[i] + h.nacks[i] + h.timeouts[i], 0) << i;
        }
    // Outside the burst and the recovery the counts are the nominal ones.
    for (std::size_t n = back; n < r.frames.size(); n += 97)
        EXPECT_EQ(r.frames[n].gyro[kImu][2], nominal.frames[n].gyro[kImu][2]) << n;
}

TEST(WorldThroughEmulator, I2cNackBurstStopsTheMagnetometerAndRecovers) {
    const SimRun r = simulate_run("i2cburst", true, "i2cburst:3@5:0.5s");
    ASSERT_GT(r.frames.size(), frame_at(8.0));
    const std::size_t on = frame_at(5.0), off = frame_at(5.5);
    std::size_t fresh_during = 0, fresh_after = 0;
    for (std::size_t n = 0; n < r.frames.size(); ++n) {
        for (int i = 0; i < 8; ++i)
            if (i != kImu) {
                ASSERT_TRUE(alive(r.frames[n], i)) << "frame " << n << " IMU " << i;
            }
        if (n >= on + 4 && n < off) fresh_during += mag_fresh(r.frames[n], kImu);
        if (n >= off + frame_at(1.0)) fresh_after += mag_fresh(r.frames[n], kImu);
    }
    EXPECT_EQ(fresh_during, 0u);
    EXPECT_GT(fresh_after, 100u);  // back at 100 Hz
    const auto& h = r.health.back();
    EXPECT_EQ(h.state[kImu], 3);
    // No sample for 100 ms: a timeout, the chip re-initialised; the AK8963 script of that re-init
    // meets the NACK (slave 4). The slave-0 NACK bit is only looked at every 64 frames.
    EXPECT_GE(h.timeouts[kImu], 1);
    EXPECT_GE(h.reinits[kImu], 1);
    EXPECT_GE(h.nacks[kImu], 1);
    for (int i = 0; i < 8; ++i)
        if (i != kImu) {
            EXPECT_EQ(h.nacks[i] + h.reinits[i], 0) << i;
        }
}

TEST(WorldThroughEmulator, GarbageReadsAreCaughtByTheConfigCheckWithinFourFrames) {
    // The bus reports success; only the driver's periodic config-table check (every 4 frames)
    // can tell: the read-back mismatches, the repair fails, the chip is re-initialised.
    const SimRun r = simulate_run("spigarbage", true, "spigarbage:3@5:0.1s");
    const std::size_t on = frame_at(5.0), off = frame_at(5.1);
    std::size_t first_dead = 0, back = 0;
    for (std::size_t n = 0; n < r.frames.size(); ++n) {
        for (int i = 0; i < 8; ++i) {
            if (i != kImu) {
                ASSERT_TRUE(alive(r.frames[n], i)) << "frame " << n << " IMU " << i;
            }
        }
        if (n >= on && first_dead == 0 && !alive(r.frames[n], kImu)) first_dead = n;
        if (n >= off && back == 0 && alive(r.frames[n], kImu)) back = n;
    }
    ASSERT_GT(first_dead, 0u);
    EXPECT_LE(first_dead - on, 4u);
    ASSERT_GT(back, off);
    const auto& h = r.health.back();
    EXPECT_EQ(h.state[kImu], 3);
    EXPECT_GT(h.injected_errors[kImu], 0);
    EXPECT_GE(h.reinits[kImu], 1);
    EXPECT_GT(h.config_drift[kImu] + h.id_failures[kImu], 0);
    // A frame that finds drift costs 4 transfers (burst, check read, repair write, read-back):
    // more than the 2 of hal/mpu9250/README.md, which holds for every other state.
    EXPECT_LE(h.max_transfers_per_frame[kImu], 4);
    for (int i = 0; i < 8; ++i) {
        if (i != kImu) {
            EXPECT_LE(h.max_transfers_per_frame[i], 2) << i;
        }
    }
}

TEST(WorldThroughEmulator, BusFaultSpecsAreCheckedAndNeedTheEmulator) {
    FaultPlan p;
    add_faults("spiburst:2@10:40f,i2cburst:5@3~3.5,spigarbage:1@4", p);
    ASSERT_EQ(p.imu.size(), 3u);
    EXPECT_TRUE(p.imu[2].bus());
    EXPECT_EQ(p.imu[0].frames, 40);
    EXPECT_EQ(p.imu[0].imu, 2);
    EXPECT_DOUBLE_EQ(p.imu[1].until_s, 3.5);
    FaultPlan d;
    add_faults("spiburst:1@2", d);
    EXPECT_DOUBLE_EQ(d.imu[0].until_s, 2.1);  // default 0.1 s
    for (const char* bad : {"spiburst:9@1", "spiburst:1", "spiburst:1@2:0f", "i2cburst:1@2:-1", "spiburst:1@2:1s~3"}) {
        FaultPlan q;
        EXPECT_THROW(add_faults(bad, q), WorldError) << bad;
    }
    try {
        simulate_run("needs_emulator", false, "spiburst:3@1");
        FAIL();
    } catch (const WorldError& e) {
        EXPECT_TRUE(has_substr(e.what(), "--through-emulator"));
    }
}

}  // namespace
