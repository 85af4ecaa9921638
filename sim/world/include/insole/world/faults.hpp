// Fault injection into a simulated recording (`insole sim --fault SPEC[,SPEC...]` or
// `--faults FILE.json` holding {"faults": ["SPEC", ...]}). Per-IMU faults rewrite the board's raw
// frames; recording-level faults change which frames are written, their timestamps or the
// world itself. SPEC (times in s, an optional "s" suffix; I an IMU index 0-7):
//   dead:I@T          IMU I stops answering at T (imu_status 0, registers 0)
//   stuck:I@T         IMU I's accel/gyro/mag registers freeze at their value at T
//   saturated:I@T     IMU I's accel and gyro registers sit at the int16 limits from T
//   magabsent:I       IMU I's AK8963 never answers (no fresh sample, registers 0)
//   drop:P%           P % of the frames are not written (seeded, uniform)
//   jump:D@T          every timestamp from T on is D s later (a clock jump; truth follows)
//   nan:N@T           N frames from T written as fused INSOLE_IMU samples with NaN / +-Inf
//   magdisturb:S0-S1  strong dipoles (300 A m^2, every 1.5 m, 0.6 m away) along path metres S0..S1
//   still:D@T         the walker stands still for D s at the first stance after T (T "mid" = halfway)
//   spiburst:I@T[:D]  every SPI transfer to IMU I fails from T for D (s, or "40f" frames; default
//                     0.1 s); only with --through-emulator (injected in the emulated transport)
//   i2cburst:I@T[:D]  IMU I's AK8963 NACKs every I2C-master transaction from T for D (same form)
//   spigarbage:I@T[:D] every SPI read of IMU I returns random bytes, the bus reporting success
// Every fault may end with "~T2" (not magabsent, drop, magdisturb): it lasts until T2.
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace insole::world {

struct ImuFault {
    enum class Kind { Dead, Stuck, Saturated, MagAbsent, SpiBurst, I2cBurst, SpiGarbage };
    Kind kind = Kind::Dead;
    int imu = 0;
    double from_s = 0.0;
    double until_s = std::numeric_limits<double>::infinity();
    int frames = 0;  // bursts given in frames ("40f"): until_s is set from the frame rate
    bool bus() const { return kind == Kind::SpiBurst || kind == Kind::I2cBurst || kind == Kind::SpiGarbage; }
};

struct FaultPlan {
    std::vector<ImuFault> imu;
    double drop_fraction = 0.0;
    struct Jump {
        double at_s = 0.0, by_s = 0.0;
    };
    std::vector<Jump> jumps;
    struct NonFinite {
        double at_s = 0.0;
        int frames = 0;
    };
    std::vector<NonFinite> nonfinite;
    struct MagDisturbance {
        double from_m = 0.0, to_m = 0.0;
    };
    std::vector<MagDisturbance> mag_disturbances;
    double still_s = 0.0;
    double still_after_s = -1.0;  // < 0: halfway through the walk
    std::vector<std::string> specs;  // as given, for the INSOLE_INFO json

    bool empty() const { return specs.empty(); }
    bool has_bus_faults() const {
        for (const auto& f : imu)
            if (f.bus()) return true;
        return false;
    }
};

// Adds one or more comma-separated SPECs; throws WorldError "fault 'SPEC': what is wrong".
void add_faults(const std::string& specs, FaultPlan& plan);
// {"faults": ["SPEC", ...]}; throws WorldError naming the file and the key.
void load_faults_file(const std::string& path, FaultPlan& plan);

}  // namespace insole::world
