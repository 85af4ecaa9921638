// End-to-end tests of the `insole` executable.
#include "insole/recording/trajectory_csv.hpp"
#include "recording_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sys/wait.h>

#ifndef INSOLE_CLI_PATH
#error "INSOLE_CLI_PATH must name the insole executable"
#endif

namespace insole::test {
namespace {

struct RunResult {
    int exit_code = -1;
    std::string stdout_text;
    std::string stderr_text;
};

// Runs `insole <args>` (arguments are trusted test strings without quotes).
RunResult run_cli(const std::string& args) {
    const std::string err_path = temp_path("stderr.txt");
    const std::string cmd = std::string("'") + INSOLE_CLI_PATH + "' " + args + " 2>'" + err_path + "'";
    RunResult r;
    FILE* p = popen(cmd.c_str(), "r");
    if (p == nullptr) return r;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.stdout_text.append(buf, n);
    const int status = pclose(p);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    const auto err = read_bytes(err_path);
    r.stderr_text.assign(err.begin(), err.end());
    return r;
}

TEST(Cli, HelpAndBadArguments) {
    EXPECT_EQ(run_cli("--help").exit_code, 0);
    for (const char* cmd : {"replay", "synth", "config", "bench", "sim", "calibrate", "roc", "mag-noise", "imu-calib",
                            "eval", "live", "can2lcm", "lcm-bench", "record", "soak", "smooth"}) {
        const RunResult r = run_cli(std::string(cmd) + " --help");
        EXPECT_EQ(r.exit_code, 0) << cmd;
        EXPECT_NE(r.stdout_text.find("usage: insole"), std::string::npos) << cmd;
    }
    EXPECT_EQ(run_cli("").exit_code, 2);
    EXPECT_EQ(run_cli("frobnicate").exit_code, 2);
    const RunResult unknown = run_cli("replay x.lcm -o y.csv --bogus");
    EXPECT_EQ(unknown.exit_code, 2);
    EXPECT_NE(unknown.stderr_text.find("unknown option --bogus"), std::string::npos) << unknown.stderr_text;
    EXPECT_EQ(run_cli("replay x.lcm").exit_code, 2);  // -o missing
    EXPECT_EQ(run_cli("synth --seconds 10").exit_code, 2);  // -o missing
    EXPECT_EQ(run_cli("synth -o x.lcm --seconds ten").exit_code, 2);
    EXPECT_EQ(run_cli("bench --samples 10").exit_code, 2);
}

// One grammar: -o for the primary output, --truth always a flag. The old spellings work for one
// release and print one warning line each; the new ones print none.
bool has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

TEST(Cli, OldSpellingsOfTheOutputStillWorkAndWarn) {
    const std::string rec = temp_path("walk.lcm"), truth = temp_path("walk_truth.csv");
    ASSERT_EQ(run_cli("synth -o '" + rec + "' --seconds 5 --truth '" + truth + "'").exit_code, 0);
    const std::string new_csv = temp_path("new.csv"), old_csv = temp_path("old.csv");
    const RunResult now = run_cli("replay '" + rec + "' -o '" + new_csv + "'");
    ASSERT_EQ(now.exit_code, 0) << now.stderr_text;
    EXPECT_FALSE(has(now.stderr_text, "deprecated")) << now.stderr_text;
    const RunResult old = run_cli("replay '" + rec + "' --csv '" + old_csv + "'");
    ASSERT_EQ(old.exit_code, 0) << old.stderr_text;
    EXPECT_TRUE(has(old.stderr_text, "insole replay: warning: --csv is deprecated, use -o\n")) << old.stderr_text;
    EXPECT_EQ(read_bytes(old_csv), read_bytes(new_csv));
    EXPECT_EQ(run_cli("replay '" + rec + "' --output '" + new_csv + "'").exit_code, 0);
    EXPECT_EQ(run_cli("replay '" + rec + "' -o '" + new_csv + "' --csv '" + old_csv + "'").exit_code, 2);  // twice

    const std::string new_json = temp_path("new.json"), old_json = temp_path("old.json");
    const RunResult ev = run_cli("eval --truth '" + truth + "' '" + new_csv + "' -o '" + new_json + "'");
    ASSERT_EQ(ev.exit_code, 0) << ev.stderr_text;
    EXPECT_FALSE(has(ev.stderr_text, "deprecated")) << ev.stderr_text;
    const RunResult ev_old = run_cli("eval --truth '" + truth + "' '" + new_csv + "' --json '" + old_json + "'");
    ASSERT_EQ(ev_old.exit_code, 0) << ev_old.stderr_text;
    EXPECT_TRUE(has(ev_old.stderr_text, "insole eval: warning: --json is deprecated, use -o\n")) << ev_old.stderr_text;
    EXPECT_EQ(read_bytes(old_json), read_bytes(new_json));
    EXPECT_GT(read_bytes(new_json).size(), 100u);
}

TEST(Cli, PositionalTruthStillWorksAndWarns) {
    // Missing files: the arguments parse (exit 1, the file named), or do not (exit 2).
    const std::string rec = temp_path("absent.lcm"), truth = temp_path("absent_truth.csv"), dir = temp_path("");
    const RunResult now = run_cli("roc '" + rec + "' --truth '" + truth + "' -o '" + dir + "'");
    EXPECT_EQ(now.exit_code, 1) << now.stderr_text;
    EXPECT_TRUE(has(now.stderr_text, "absent_truth.csv")) << now.stderr_text;
    EXPECT_FALSE(has(now.stderr_text, "deprecated")) << now.stderr_text;
    const RunResult old = run_cli("roc '" + rec + "' '" + truth + "' -o '" + dir + "'");
    EXPECT_EQ(old.exit_code, 1) << old.stderr_text;
    EXPECT_TRUE(has(old.stderr_text, "insole roc: warning: RECORDING TRUTH.csv (a positional truth) is deprecated, "
                                     "use RECORDING --truth TRUTH.csv\n"))
        << old.stderr_text;
    EXPECT_TRUE(has(old.stderr_text, "absent_truth.csv")) << old.stderr_text;
    // Two recordings, one --truth: a usage error that counts them.
    const RunResult odd = run_cli("roc a.lcm b.lcm --truth '" + truth + "' -o '" + dir + "'");
    EXPECT_EQ(odd.exit_code, 2);
    EXPECT_TRUE(has(odd.stderr_text, "2 recordings, 1 --truth")) << odd.stderr_text;

    const RunResult mn = run_cli("mag-noise '" + rec + "' --truth '" + truth + "'");
    EXPECT_EQ(mn.exit_code, 1) << mn.stderr_text;
    EXPECT_FALSE(has(mn.stderr_text, "deprecated")) << mn.stderr_text;
    const RunResult mn_old = run_cli("mag-noise '" + rec + "' '" + truth + "'");
    EXPECT_EQ(mn_old.exit_code, 1) << mn_old.stderr_text;
    EXPECT_TRUE(has(mn_old.stderr_text,
                    "insole mag-noise: warning: a positional TRUTH.csv is deprecated, use --truth TRUTH.csv\n"))
        << mn_old.stderr_text;
    EXPECT_EQ(run_cli("mag-noise '" + rec + "' '" + truth + "' --truth '" + truth + "'").exit_code, 2);
}

TEST(Cli, MissingRecordingFails) {
    const RunResult r = run_cli("replay '" + temp_path("none.lcm") + "' -o '" + temp_path("t.csv") + "'");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.stderr_text.find("cannot open"), std::string::npos) << r.stderr_text;
}

TEST(Cli, MethodsAreCheckedByName) {
    const std::string rec = temp_path("rec.lcm");
    write_recording(rec, make_samples(10));
    // Every aid runs on a recording without a magnetometer: it simply never fires.
    for (const char* m : {"zupt", "qsf", "iqsf", "proposed"}) {
        const RunResult r = run_cli("replay '" + rec + "' -o '" + temp_path("t.csv") + "' --method " + m);
        EXPECT_EQ(r.exit_code, 0) << m << ": " << r.stderr_text;
    }
    // No calibration and a recording not calibrated at the source: the aid is switched off, said so
    // with the counts the summary always has; a method from --config alone is named too.
    const RunResult off = run_cli("replay '" + rec + "' -o '" + temp_path("t.csv") + "' --method iqsf");
    EXPECT_TRUE(has_substr(off.stderr_text, "heading aid iqsf: 0 detections, 0 updates: heading aid off: no magnetometer calibration"));
    {
        std::ofstream(temp_path("m.json")) << R"({"mag": {"method": 3}})";
        const RunResult cfg_only =
            run_cli("replay '" + rec + "' -o '" + temp_path("t.csv") + "' --config '" + temp_path("m.json") + "' --calib identity");
        EXPECT_EQ(cfg_only.exit_code, 0) << cfg_only.stderr_text;
        EXPECT_TRUE(has_substr(cfg_only.stderr_text, "heading aid proposed: ")) << cfg_only.stderr_text;
        EXPECT_TRUE(has_substr(cfg_only.stderr_text, "magnetometer: the raw field (--calib identity)"));
    }
    const RunResult bad = run_cli("replay '" + rec + "' -o '" + temp_path("t.csv") + "' --method ekf");
    EXPECT_EQ(bad.exit_code, 2);
    EXPECT_NE(bad.stderr_text.find("ekf"), std::string::npos) << bad.stderr_text;
    EXPECT_EQ(run_cli("replay '" + rec + "' -o '" + temp_path("t.csv") + "' --float --double").exit_code, 2);
}

TEST(Cli, ConfigDumpIsAValidConfigFile) {
    const RunResult dump = run_cli("config --dump");
    ASSERT_EQ(dump.exit_code, 0) << dump.stderr_text;
    EXPECT_NE(dump.stdout_text.find("\"zupt_sigma_m_s\""), std::string::npos);
    const std::string params = temp_path("params.json");
    write_bytes(params, std::vector<char>(dump.stdout_text.begin(), dump.stdout_text.end()));
    const RunResult again = run_cli("config --dump --config '" + params + "'");
    EXPECT_EQ(again.exit_code, 0) << again.stderr_text;
    EXPECT_EQ(again.stdout_text, dump.stdout_text);

    const std::string bad = temp_path("bad.json");
    const std::string text = R"({"shoe": {"gama": 1}})";
    write_bytes(bad, std::vector<char>(text.begin(), text.end()));
    const RunResult r = run_cli("config --dump --config '" + bad + "'");
    EXPECT_EQ(r.exit_code, 2);  // a bad parameter is a bad argument
    EXPECT_NE(r.stderr_text.find(bad + ": unknown key 'shoe.gama'"), std::string::npos) << r.stderr_text;
}

// Issue 20: a negative SHOE gamma walked 11 km with exit status 0. Now: refused by name with the
// range, exit 2, no trajectory; a far value replays with a warning; --ranges prints the table.
TEST(Cli, OutOfRangeParameterIsRefusedAndFarOneWarns) {
    const std::string rec = temp_path("rec.lcm");
    write_recording(rec, make_samples(50));
    const std::string params = temp_path("params.json");
    const std::string text = R"({"shoe": {"gamma": -1}})";
    write_bytes(params, std::vector<char>(text.begin(), text.end()));
    const std::string traj = temp_path("t.csv");
    std::remove(traj.c_str());
    const RunResult r = run_cli("replay '" + rec + "' --csv '" + traj + "' --config '" + params + "'");
    EXPECT_EQ(r.exit_code, 2) << r.stderr_text;
    EXPECT_TRUE(has_substr(r.stderr_text, "insole replay: error: " + params + ": shoe.gamma = -1 is outside [100, 1e8]"));
    EXPECT_TRUE(read_bytes(traj).empty()) << "a trajectory was written";

    const std::string far = temp_path("far.json");
    const std::string text2 = R"({"shoe": {"gamma": 5e7}})";
    write_bytes(far, std::vector<char>(text2.begin(), text2.end()));
    const RunResult w = run_cli("replay '" + rec + "' --csv '" + traj + "' --config '" + far + "'");
    EXPECT_EQ(w.exit_code, 0) << w.stderr_text;
    EXPECT_TRUE(has_substr(w.stderr_text, "insole replay: warning: " + far +
                                              ": shoe.gamma = 5e7 is far from the validated values [1000, 1e6]"));

    const RunResult ranges = run_cli("config --ranges");
    EXPECT_EQ(ranges.exit_code, 0);
    EXPECT_TRUE(has_substr(ranges.stdout_text, "shoe.gamma"));
    EXPECT_TRUE(has_substr(ranges.stdout_text, "valid [100, 1e8]"));
}

// The replay summary counts the timing defects it saw (issue 20, "Any input rate").
TEST(Cli, ReplaySummaryCountsGapsDuplicatesAndReversals) {
    auto samples = make_samples(200);  // 400 Hz, 2500 us apart
    for (std::size_t i = 150; i < samples.size(); ++i) samples[i].t_us += 10000;  // one gap of 5 periods
    samples[120].t_us += 500;                                          // jitter: 3000 then 2000 us
    const auto old = samples[60];
    samples.insert(samples.begin() + 100, old);                        // a reversal (an old row again)
    const auto dup = samples[49];
    samples.insert(samples.begin() + 50, dup);                         // a duplicate row
    const std::string rec = temp_path("rec.lcm");
    write_recording(rec, samples);
    const RunResult r = run_cli("replay '" + rec + "' --csv '" + temp_path("t.csv") + "'");
    EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
    EXPECT_TRUE(has_substr(r.stderr_text, "; timing at 400 Hz: periods 2.000-12.500 ms, 1 gaps > 1.5 periods, 2 off by > "
                                          "10 %, 1 duplicate and 1 reversed timestamps (dropped)"));
}

double path_length_m(const std::vector<recording::TrajectoryRow>& rows) {
    double d = 0.0;
    for (std::size_t i = 1; i < rows.size(); ++i)
        d += std::hypot(rows[i].pos_m[0] - rows[i - 1].pos_m[0], rows[i].pos_m[1] - rows[i - 1].pos_m[1]);
    return d;
}

// The navigator reproduces the synthetic walk: final position and distance within 1 %.
void check_replay_of_synth(const char* precision) {
    const std::string rec = temp_path("walk.lcm");
    const std::string truth_csv = temp_path("truth.csv");
    const std::string traj_csv = temp_path("traj.csv");
    const RunResult synth = run_cli("synth -o '" + rec + "' --seconds 30 --seed 3 --truth '" + truth_csv + "'");
    ASSERT_EQ(synth.exit_code, 0) << synth.stderr_text;
    const RunResult replay = run_cli("replay '" + rec + "' -o '" + traj_csv + "' " + precision);
    ASSERT_EQ(replay.exit_code, 0) << replay.stderr_text;
    EXPECT_NE(replay.stderr_text.find("insole replay: "), std::string::npos);

    const auto truth = recording::read_trajectory_csv(truth_csv);
    const auto traj = recording::read_trajectory_csv(traj_csv);
    ASSERT_EQ(traj.size(), truth.size());  // every sample accepted
    const double truth_distance = path_length_m(truth);
    EXPECT_NEAR(truth_distance, 27 * 1.4, 1e-9);
    EXPECT_NEAR(path_length_m(traj), truth_distance, 0.01 * truth_distance);
    const double end_error = std::hypot(traj.back().pos_m[0] - truth.back().pos_m[0],
                                        traj.back().pos_m[1] - truth.back().pos_m[1]);
    EXPECT_LT(end_error, 0.01 * truth_distance) << replay.stderr_text;
}

TEST(Cli, ReplayReproducesSyntheticWalkDouble) { check_replay_of_synth("--double"); }
TEST(Cli, ReplayReproducesSyntheticWalkFloat) { check_replay_of_synth("--float"); }

TEST(Cli, ReplayOfDamagedRecordingKeepsPrefix) {
    const std::string rec = temp_path("walk.lcm");
    ASSERT_EQ(run_cli("synth -o '" + rec + "' --seconds 5").exit_code, 0);
    auto bytes = read_bytes(rec);
    bytes.resize(bytes.size() - 30);
    write_bytes(rec, bytes);
    const std::string traj_csv = temp_path("traj.csv");
    const RunResult r = run_cli("replay '" + rec + "' -o '" + traj_csv + "'");
    EXPECT_EQ(r.exit_code, 3);
    EXPECT_NE(r.stderr_text.find("truncated event"), std::string::npos) << r.stderr_text;
    EXPECT_EQ(recording::read_trajectory_csv(traj_csv).size(), 2000u);  // 2001 samples, last one cut
}

TEST(Cli, ReplayReportsDroppedSamples) {
    const std::string rec = temp_path("rec.lcm");
    auto samples = make_samples(400);
    samples[10].gyro[0] = std::nanf("");
    samples[20].t_us = samples[19].t_us;
    write_recording(rec, samples);
    const std::string traj_csv = temp_path("traj.csv");
    const RunResult r = run_cli("replay '" + rec + "' -o '" + traj_csv + "'");
    EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find("source row 10: non-finite gyro"), std::string::npos) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find("400 samples read, 2 dropped (1 non-finite, 1 time not increasing)"),
              std::string::npos)
        << r.stderr_text;
    const auto rows = recording::read_trajectory_csv(traj_csv);
    EXPECT_EQ(rows.size(), 398u);
    for (const auto& row : rows)
        for (double v : row.pos_m) EXPECT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace insole::test
