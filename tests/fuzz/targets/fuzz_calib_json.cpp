// The two calibration JSON parsers on the same text: the magnetometer calibration of `insole
// calibrate` / `--calib` (config::parse_mag_calibration, what load_mag_calibration runs on the
// file's text; only ConfigError may escape) and the per-IMU calibration of `insole imu-calib` /
// `--imu-calib` (world::parse_imu_calibration; only WorldError). An accepted magnetometer
// calibration is finite and invertible; an accepted per-IMU calibration survives
// imu_calibration_json -> parse again unchanged.
#include "fuzz_util.hpp"

#include "config_json.hpp"
#include "insole/world/error.hpp"
#include "insole/world/imu_calib.hpp"

#include <nlohmann/json.hpp>

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace insole;
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const nav::MagCalibration<double> c = config::parse_mag_calibration(text, "fuzz_calib.json");
        if (c.planar == c.spatial) fuzz::violated("a calibration is exactly one of planar or spatial");
        if (c.planar && !(c.offset2.allFinite() && c.matrix2.allFinite() && std::fabs(c.matrix2.determinant()) > 0))
            fuzz::violated("accepted planar calibration is non-finite or singular");
        if (c.spatial && !(c.offset3.allFinite() && c.matrix3.allFinite() && std::fabs(c.matrix3.determinant()) > 0))
            fuzz::violated("accepted spatial calibration is non-finite or singular");
    } catch (const config::ConfigError&) {
    }
    try {
        const world::ImuCalibFile c = world::parse_imu_calibration(text, "fuzz_imu_calib.json", {});
        const std::string once = world::imu_calibration_json(c).dump();
        const world::ImuCalibFile again = world::parse_imu_calibration(once, "round trip", {});
        if (world::imu_calibration_json(again).dump() != once) fuzz::violated("imu_calibration_json round trip");
    } catch (const world::WorldError&) {
    }
    return 0;
}
