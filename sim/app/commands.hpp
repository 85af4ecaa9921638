// The `insole` subcommands. Each gets the arguments after its name, prints a one-line summary
// on stderr at the end and returns an exit code (cli::ExitCode); errors are thrown
// (cli::UsageError for bad arguments, anything else is a failure) and reported by main().
#pragma once

#include "insole/nav/mag_features.hpp"

#include <string>
#include <vector>

namespace insole::cli {

using Args = std::vector<std::string>;

int run_replay(const Args& args);
int run_smooth(const Args& args);       // cmd_smooth.cpp
int run_synth(const Args& args);
int run_config(const Args& args);
int run_bench(const Args& args);
int run_sim(const Args& args);
int run_eval(const Args& args);
int run_calibrate(const Args& args);
int run_roc(const Args& args);        // cmd_roc.cpp
int run_mag_noise(const Args& args);  // cmd_roc.cpp
int run_imu_calib(const Args& args);

int run_live(const Args& args);         // cmd_live.cpp
int run_can2lcm(const Args& args);      // cmd_can2lcm.cpp
int run_lcm_bench(const Args& args);    // replay_driver.cpp
int run_record(const Args& args);       // cmd_record.cpp
int run_link(const Args& args);         // cmd_link.cpp
int run_soak(const Args& args);         // cmd_soak.cpp
int run_crew_sim(const Args& args);     // cmd_crew_sim.cpp
int run_export(const Args& args);       // cmd_export.cpp (runs tools/py/run export)

}  // namespace insole::cli
