// NavConfig <-> JSON. Keys mirror the struct field names, nested objects `noise` and `shoe`:
//   {"shoe": {"gamma": 3e5}, "zupt_sigma_m_s": 0.01}
// Reading overlays only the keys present; an unknown key or a value of the wrong type is an
// error naming the key and the source.
#pragma once

#include "insole/nav/config.hpp"
#include "insole/nav/mag_features.hpp"

#include <nlohmann/json_fwd.hpp>

#include <optional>
#include <stdexcept>
#include <string>

namespace insole::config {

class ConfigError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Every field, with its current value.
nlohmann::json to_json(const nav::NavConfig& cfg);

// Overlay `j` (must be an object) onto `cfg`; `source` names the origin in messages.
void apply_json(const nlohmann::json& j, const std::string& source, nav::NavConfig& cfg);

// Read a params.json file and overlay it.
void apply_config_file(const std::string& path, nav::NavConfig& cfg);
// The same on the file's text already in memory (fuzzing); `source` names it in messages.
void apply_config_text(const std::string& text, const std::string& source, nav::NavConfig& cfg);

// Overlay the "noise" object of a recording's info json and its "gyro_bias" prior_rad_s (the
// descriptor's per-sensor bias prior, as gyro_bias_prior_rad_s); other keys are the importer's
// report and are ignored. An empty string means no override.
void apply_recording_noise(const std::string& info_json, const std::string& source, nav::NavConfig& cfg);

// The magnetometer calibration file that `insole calibrate` writes and `--calib` reads
// ({"format": "insole-magcal/1", "kind": "planar"|"spatial", "offset_ut": [...], "matrix": [...]}).
inline constexpr const char* kMagCalibFormat = "insole-magcal/1";
// Parse its text; `source` names it in messages. Throws ConfigError ("SOURCE: invalid calibration
// file: why") on anything but a well-formed, finite, non-singular calibration.
nav::MagCalibration<double> parse_mag_calibration(const std::string& text, const std::string& source);
// Read the file and parse it (ConfigError also when it cannot be opened).
nav::MagCalibration<double> load_mag_calibration(const std::string& path);

// The field the heading aid reads, for `insole replay` and `insole smooth` (`calib`: their
// --calib value). A file: that calibration. "identity": the raw field, on purpose. None: the raw
// field when the recording says its magnetometer is calibrated at the source (info json
// "mag_calibration": {"factory": true}, from the descriptor); otherwise a heading aid in `cfg`
// (mag.method) is switched off, so that an uncalibrated field (hard iron of tens of uT on the
// simulated boards) never turns the track: the aid degrades to pure ZUPT and `note` says so.
struct MagCalibrationChoice {
    nav::MagCalibration<double> cal{};
    std::uint32_t requested_method = 0;  // mag.method before the choice
    bool aid_off = false;                // switched off here: no calibration
    std::string note;                    // what the summary says about the field, "" for a file
};
MagCalibrationChoice choose_mag_calibration(const std::optional<std::string>& calib, const std::string& info_json,
                                            const std::string& source, nav::NavConfig& cfg);
// The info json's "mag_calibration": {"factory": bool} (false when absent or the json empty).
bool recording_mag_factory_calibrated(const std::string& info_json, const std::string& source);

}  // namespace insole::config
