// `insole`: host command-line tool of the foot-mounted navigation product.
#include "cli.hpp"
#include "commands.hpp"
#include "config_json.hpp"
#include "config_ranges.hpp"

#include <cstdio>
#include <exception>
#include <string>

namespace {

using insole::cli::Args;

struct Command {
    const char* name;
    int (*run)(const Args&);
    const char* summary;
};

const Command kCommands[] = {
    {"replay", insole::cli::run_replay, "run the navigator on a recording, write the trajectory CSV"},
    {"smooth", insole::cli::run_smooth, "after the mission: RTS-smoothed trajectory (+ sigma), optional check-ins"},
    {"synth", insole::cli::run_synth, "write a deterministic synthetic walk recording (+ truth CSV)"},
    {"config", insole::cli::run_config, "print the navigation config as JSON (--dump)"},
    {"bench", insole::cli::run_bench, "time the navigator (float and double) on a synthetic walk"},
    {"sim", insole::cli::run_sim, "simulate a world scenario: raw 8-IMU recording + truth + landmarks"},
    {"export", insole::cli::run_export, "pose tracks of an LCM log as GeoJSON and Foxglove MCAP (tools/py)"},
    {"crew-sim", insole::cli::run_crew_sim, "N simulated responders on one site: a recording per foot + the crew's LCM log"},
    {"calibrate", insole::cli::run_calibrate, "magnetometer calibration from a calibration walk (calib.json)"},
    {"roc", insole::cli::run_roc, "ROC of the QSF / iQSF / proposed detectors against the simulator's labels"},
    {"mag-noise", insole::cli::run_mag_noise, "GLRT noise figures (sigma_psi, sigma_I, sigma_m) from quasi-static stances"},
    {"imu-calib", insole::cli::run_imu_calib, "per-IMU relative calibration of the array (insole replay --imu-calib)"},
    {"eval", insole::cli::run_eval, "score a trajectory CSV against the simulator's truth"},
    {"live", insole::cli::run_live, "navigator on a live LCM bus: INSOLE_IMU/RAW in, pose/step/detector/health out"},
    {"can2lcm", insole::cli::run_can2lcm, "bridge the CAN stream (SocketCAN or candump log) to LCM pose/step/health"},
    {"lcm-bench", insole::cli::run_lcm_bench, "replay throughput with and without LCM publishing"},
    {"record", insole::cli::run_record, "capture the board's serial stream (raw frames) into a recording"},
    {"link", insole::cli::run_link, "configure a board over its serial link: set-identity, show-identity"},
    {"soak", insole::cli::run_soak, "hours of simulated walking through the full pipeline, health checked"},
};

void print_usage(std::FILE* f) {
    std::fprintf(f, "usage: insole <command> [options]   ('insole <command> --help' for details)\n\ncommands:\n");
    for (const auto& c : kCommands) std::fprintf(f, "  %-9s %s\n", c.name, c.summary);
    std::fprintf(f,
                 "\nexit codes: 0 ok, 1 failure, 2 bad arguments or parameters (--config, --calib, a "
                 "recording's noise block: 'insole config --ranges'), 3 damaged input (valid prefix processed)\n");
}

}  // namespace

int main(int argc, char** argv) {
    using namespace insole::cli;
    if (argc < 2) {
        print_usage(stderr);
        return kExitUsage;
    }
    const std::string name = argv[1];
    if (name == "--help" || name == "-h" || name == "help") {
        print_usage(stdout);
        return kExitOk;
    }
    for (const auto& c : kCommands) {
        if (name != c.name) continue;
        set_program_name(std::string("insole ") + c.name);
        const char* cmd_name = c.name;
        insole::config::set_warning_sink(
            [cmd_name](const std::string& text) { std::fprintf(stderr, "insole %s: warning: %s\n", cmd_name, text.c_str()); });
        try {
            return c.run(Args(argv + 2, argv + argc));
        } catch (const UsageError& e) {
            std::fprintf(stderr, "insole %s: error: %s (see 'insole %s --help')\n", c.name, e.what(), c.name);
            return kExitUsage;
        } catch (const insole::config::ConfigError& e) {  // a parameter is input: a bad one is a bad argument
            std::fprintf(stderr, "insole %s: error: %s\n", c.name, e.what());
            return kExitUsage;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "insole %s: error: %s\n", c.name, e.what());
            return kExitFailure;
        }
    }
    std::fprintf(stderr, "insole: error: unknown command '%s'\n\n", name.c_str());
    print_usage(stderr);
    return kExitUsage;
}
