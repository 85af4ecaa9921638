// params.json <-> NavConfig.
#include "config_json.hpp"
#include "config_ranges.hpp"
#include "recording_fixtures.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

namespace insole::test {
namespace {

using config::ConfigError;
using nlohmann::json;

std::string error_of(const json& j) {
    nav::NavConfig cfg;
    try {
        config::apply_json(j, "params.json", cfg);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

TEST(ConfigJson, DumpHasEveryFieldAndRoundTrips) {
    const nav::NavConfig defaults;
    const json dumped = config::to_json(defaults);
    EXPECT_EQ(dumped.at("noise").size(), 4u);
    EXPECT_EQ(dumped.at("shoe").at("gamma"), defaults.shoe.gamma);
    EXPECT_EQ(dumped.at("reorthonormalize_every"), defaults.reorthonormalize_every);

    // Overlaying a modified dump onto defaults reproduces every modified value.
    json changed = json::parse(dumped.dump());
    changed["shoe"]["gamma"] = 1.5e6;
    changed["shoe"]["adaptive"] = false;
    changed["noise"]["accel_noise_m_s2"] = 0.2;
    changed["zupt_sigma_m_s"] = 0.02;
    changed["reorthonormalize_every"] = 7;
    nav::NavConfig cfg;
    config::apply_json(changed, "params.json", cfg);
    EXPECT_EQ(config::to_json(cfg), changed);
    EXPECT_EQ(cfg.shoe.gamma, 1.5e6);
    EXPECT_FALSE(cfg.shoe.adaptive);
    EXPECT_EQ(cfg.noise.accel_noise_m_s2, 0.2);
    EXPECT_EQ(cfg.reorthonormalize_every, 7u);
}

TEST(ConfigJson, PartialOverlayTouchesOnlyGivenKeys) {
    nav::NavConfig cfg;
    config::apply_json(json::parse(R"({"shoe": {"gamma": 3e5}, "zupt_sigma_m_s": 0.05, "max_dt_s": 1})"),
                       "params.json", cfg);
    const nav::NavConfig defaults;
    EXPECT_EQ(cfg.zupt_sigma_m_s, 0.05);
    EXPECT_EQ(cfg.max_dt_s, 1.0);  // an integer is a valid number
    EXPECT_EQ(cfg.shoe.window_s, defaults.shoe.window_s);
    EXPECT_EQ(cfg.noise.gyro_noise_rad_s, defaults.noise.gyro_noise_rad_s);
}

TEST(ConfigJson, UnknownKeyNamesKeyAndFile) {
    EXPECT_EQ(error_of(json::parse(R"({"shoe": {"gama": 1}})")), "params.json: unknown key 'shoe.gama'");
    EXPECT_EQ(error_of(json::parse(R"({"zupt_sigma": 1})")), "params.json: unknown key 'zupt_sigma'");
}

TEST(ConfigJson, WrongTypeNamesKeyAndFile) {
    EXPECT_EQ(error_of(json::parse(R"({"shoe": {"gamma": "big"}})")),
              "params.json: key 'shoe.gamma' must be a number, got string");
    EXPECT_EQ(error_of(json::parse(R"({"shoe": {"adaptive": 1}})")),
              "params.json: key 'shoe.adaptive' must be true or false, got number 1");
    EXPECT_EQ(error_of(json::parse(R"({"reorthonormalize_every": -1})")),
              "params.json: key 'reorthonormalize_every' must be an integer in [0, 4294967295], got number -1");
    EXPECT_EQ(error_of(json::parse(R"({"reorthonormalize_every": 2.5})")),
              "params.json: key 'reorthonormalize_every' must be an integer in [0, 4294967295], got number 2.5");
    EXPECT_EQ(error_of(json::parse(R"({"noise": 3})")), "params.json: key 'noise' must be a JSON object");
    EXPECT_EQ(error_of(json::parse("[1, 2]")), "params.json: top level must be a JSON object");
}

TEST(ConfigJson, FileErrors) {
    nav::NavConfig cfg;
    const std::string missing = temp_path("missing.json");
    EXPECT_THROW(config::apply_config_file(missing, cfg), ConfigError);

    const std::string bad = temp_path("bad.json");
    const std::string text = "{\"shoe\": {\"gamma\": }";
    write_bytes(bad, std::vector<char>(text.begin(), text.end()));
    try {
        config::apply_config_file(bad, cfg);
        FAIL() << "no exception";
    } catch (const ConfigError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(bad + ": invalid JSON", 0), 0u) << e.what();
    }

    const std::string wrong = temp_path("wrong.json");
    const std::string text2 = R"({"shoe": {"gamma_mni": 1}})";
    write_bytes(wrong, std::vector<char>(text2.begin(), text2.end()));
    try {
        config::apply_config_file(wrong, cfg);
        FAIL() << "no exception";
    } catch (const ConfigError& e) {
        EXPECT_EQ(std::string(e.what()), wrong + ": unknown key 'shoe.gamma_mni'");
    }
}

TEST(ConfigJson, RecordingNoiseOverridesOnlyNoise) {
    nav::NavConfig cfg;
    config::apply_recording_noise(
        R"({"noise": {"gyro_noise_rad_s": 0.004, "accel_noise_m_s2": 0.07}, "rows_read": 10, "dropped": {"nan": 1}})",
        "rec.lcm: INSOLE_INFO json", cfg);
    EXPECT_EQ(cfg.noise.gyro_noise_rad_s, 0.004);
    EXPECT_EQ(cfg.noise.accel_noise_m_s2, 0.07);
    EXPECT_EQ(cfg.noise.gyro_bias_rw_rad_s2, nav::SensorNoise{}.gyro_bias_rw_rad_s2);

    config::apply_recording_noise("", "rec.lcm", cfg);  // no json: no change
    EXPECT_EQ(cfg.noise.gyro_noise_rad_s, 0.004);
    try {
        config::apply_recording_noise(R"({"noise": {"gyro": 1}})", "rec.lcm: INSOLE_INFO json", cfg);
        FAIL() << "no exception";
    } catch (const ConfigError& e) {
        EXPECT_EQ(std::string(e.what()), "rec.lcm: INSOLE_INFO json: unknown key 'noise.gyro'");
    }
}


// The heading aid's field (issue 22, "the aid must degrade to pure ZUPT"): without --calib it runs
// only on a field calibrated at the source; otherwise it is switched off and says so.
TEST(ConfigJson, HeadingAidWithoutCalibrationIsSwitchedOffUnlessTheSourceCalibrated) {
    const std::string src = "rec.lcm: INSOLE_INFO json";
    nav::NavConfig cfg;
    cfg.mag.method = 3;
    config::MagCalibrationChoice c = config::choose_mag_calibration(std::nullopt, "{}", src, cfg);
    EXPECT_TRUE(c.aid_off);
    EXPECT_EQ(c.requested_method, 3u);
    EXPECT_EQ(cfg.mag.method, 0u);
    EXPECT_TRUE(has_substr(c.note, "heading aid off: no magnetometer calibration"));
    EXPECT_TRUE(has_substr(c.note, "--calib identity"));

    cfg.mag.method = 3;
    c = config::choose_mag_calibration(std::nullopt, R"({"mag_calibration": {"factory": true}})", src, cfg);
    EXPECT_FALSE(c.aid_off);
    EXPECT_EQ(cfg.mag.method, 3u);
    EXPECT_TRUE(has_substr(c.note, "calibrated at the source"));

    c = config::choose_mag_calibration(std::optional<std::string>("identity"), "{}", src, cfg);
    EXPECT_FALSE(c.aid_off);
    EXPECT_EQ(cfg.mag.method, 3u);
    EXPECT_TRUE(has_substr(c.note, "raw field"));
    EXPECT_EQ(c.cal.offset2, nav::MagCalibration<double>{}.offset2);

    cfg.mag.method = 0;  // pure ZUPT: nothing to switch off, nothing to say
    c = config::choose_mag_calibration(std::nullopt, R"({"mag_calibration": {"factory": false}})", src, cfg);
    EXPECT_FALSE(c.aid_off);
    EXPECT_TRUE(c.note.empty()) << c.note;

    try {
        config::choose_mag_calibration(std::nullopt, R"({"mag_calibration": {"factory": "yes"}})", src, cfg);
        FAIL() << "no exception";
    } catch (const ConfigError& e) {
        EXPECT_TRUE(has_substr(e.what(), src + ": \"mag_calibration\" must be an object"));
    }
    try {  // a named file that is not there: its own error, not a silent identity
        config::choose_mag_calibration(std::optional<std::string>(temp_path("missing.json")), "{}", src, cfg);
        FAIL() << "no exception";
    } catch (const ConfigError& e) {
        EXPECT_TRUE(has_substr(e.what(), "missing.json: cannot open the calibration file"));
    }
}

// ---- Ranges (issue 20 part 5): the one table, sim/app/param_ranges.json ----------------------

// Captures the warnings for one test; the default sink prints to stderr.
class Warnings {
public:
    Warnings() {
        config::set_warning_sink([this](const std::string& w) { list.push_back(w); });
    }
    ~Warnings() { config::set_warning_sink({}); }
    std::string all() const {
        std::string s;
        for (const auto& w : list) s += w + "\n";
        return s;
    }
    std::vector<std::string> list;
};

// Every numeric leaf of the dump, with its dotted key; a list of numbers (height.floor_heights_m)
// is one field, its elements in `elements` (the default list may be empty).
void numeric_leaves(const json& j, const std::string& prefix, std::vector<std::pair<std::string, double>>& out,
                    std::vector<std::string>* lists = nullptr, std::vector<std::pair<std::string, double>>* elements = nullptr) {
    for (auto it = j.begin(); it != j.end(); ++it) {
        if (it->is_object())
            numeric_leaves(*it, prefix + it.key() + ".", out, lists, elements);
        else if (it->is_number())
            out.emplace_back(prefix + it.key(), it->get<double>());
        else if (it->is_array() && lists != nullptr) {
            lists->push_back(prefix + it.key());
            for (const auto& e : *it)
                if (e.is_number()) elements->emplace_back(prefix + it.key(), e.get<double>());
        }
    }
}

TEST(ConfigRanges, EveryNumericFieldHasARowAndItsDefaultIsValidated) {
    std::vector<std::pair<std::string, double>> leaves, elements;
    std::vector<std::string> lists;
    numeric_leaves(config::to_json(nav::NavConfig{}), "", leaves, &lists, &elements);
    ASSERT_EQ(leaves.size() + lists.size(), config::param_ranges("config").size())
        << "a row without a field, or a field without a row";
    for (const std::string& key : lists) ASSERT_NE(config::find_param_range("config", key), nullptr) << key;
    leaves.insert(leaves.end(), elements.begin(), elements.end());
    for (const auto& [key, v] : leaves) {
        const config::ParamRange* r = config::find_param_range("config", key);
        ASSERT_NE(r, nullptr) << key;
        EXPECT_LE(r->min, r->warn_min) << key;
        EXPECT_LE(r->warn_min, r->warn_max) << key;
        EXPECT_LE(r->warn_max, r->max) << key;
        EXPECT_TRUE((v >= r->warn_min && v <= r->warn_max) || (r->has_off && v == r->off))
            << key << " default " << v << " is not inside its validated range (nor its off value)";
        EXPECT_FALSE(r->why.empty()) << key << ": say why";
    }
    for (const char* block : {"calib", "descriptor"})
        for (const auto& r : config::param_ranges(block)) {
            EXPECT_TRUE(r.min <= r.warn_min && r.warn_min <= r.warn_max && r.warn_max <= r.max) << block << " " << r.key;
            EXPECT_FALSE(r.why.empty()) << r.key;
        }
}

// The documentation table is the generated one (regenerate: insole config --ranges --markdown).
TEST(ConfigRanges, DocsParametersMdIsCurrent) {
    std::ifstream in(std::string(INSOLE_SOURCE_DIR) + "/docs/parameters.md");
    ASSERT_TRUE(in) << "docs/parameters.md missing";
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), config::ranges_markdown())
        << "docs/parameters.md is stale: build/host/bin/insole config --ranges --markdown > docs/parameters.md";
}

// Out of range: refused by name with the range, and the config is left as it was.
void expect_refused(const char* text, const std::string& message) {
    nav::NavConfig cfg;
    const json before = config::to_json(cfg);
    EXPECT_EQ(error_of(json::parse(text)).rfind(message, 0), 0u) << error_of(json::parse(text));
    try {
        config::apply_json(json::parse(text), "params.json", cfg);
    } catch (const ConfigError&) {
    }
    EXPECT_EQ(config::to_json(cfg), before) << "a refused overlay changed the config";
}

// Inside but far: accepted, one warning naming the key.
void expect_warns(const char* text, const std::string& message) {
    Warnings w;
    nav::NavConfig cfg;
    EXPECT_NO_THROW(config::apply_json(json::parse(text), "params.json", cfg));
    ASSERT_EQ(w.list.size(), 1u) << w.all();
    EXPECT_EQ(w.list[0].rfind(message, 0), 0u) << w.list[0];
}

TEST(ConfigRanges, TopLevelOutOfRangeIsRefusedAndFarWarns) {
    expect_refused(R"({"zupt_sigma_m_s": -1})", "params.json: zupt_sigma_m_s = -1 is outside [1e-5, 1] m/s");
    expect_refused(R"({"gravity_m_s2": 1})", "params.json: gravity_m_s2 = 1 is outside [9.7, 9.9] m/s^2");
    expect_refused(R"({"reorthonormalize_every": 0})", "params.json: reorthonormalize_every = 0 is outside [1, 1e6] samples");
    expect_warns(R"({"zupt_sigma_m_s": 0.5})",
                 "params.json: zupt_sigma_m_s = 0.5 is far from the validated values [5e-4, 0.05] m/s");
    Warnings w;  // an in-range value near the default, and a feature switched off, say nothing
    nav::NavConfig cfg;
    config::apply_json(json::parse(R"({"zupt_sigma_m_s": 0.01, "zaru_sigma_1s_rad_s": 0})"), "params.json", cfg);
    EXPECT_TRUE(w.list.empty()) << w.all();
}

TEST(ConfigRanges, NoiseBlockOutOfRangeIsRefusedAndFarWarns) {
    // The issue's example: a gyro noise of 1e300 was accepted.
    expect_refused(R"({"noise": {"gyro_noise_rad_s": 1e300}})",
                   "params.json: noise.gyro_noise_rad_s = 1e300 is outside [1e-5, 1] rad/s per sample");
    expect_warns(R"({"noise": {"accel_noise_m_s2": 0.02}})",
                 "params.json: noise.accel_noise_m_s2 = 0.02 is far from the validated values [0.05, 5]");
}

TEST(ConfigRanges, ShoeOutOfRangeIsRefusedAndFarWarns) {
    // The issue's example: a negative gamma found no stance and walked 11 km with exit status 0.
    expect_refused(R"({"shoe": {"gamma": -1}})", "params.json: shoe.gamma = -1 is outside [100, 1e8]");
    expect_refused(R"({"shoe": {"window_s": 35}})", "params.json: shoe.window_s = 35 is outside [0.003, 0.2] s");
    expect_refused(R"({"shoe": {"gamma_min": 1e6, "gamma_max": 1e5}})",
                   "params.json: shoe.gamma_min = 1e6 exceeds shoe.gamma_max = 1e5");
    expect_warns(R"({"shoe": {"gamma": 5e7}})", "params.json: shoe.gamma = 5e7 is far from the validated values [1000, 1e6]");
}

TEST(ConfigRanges, MagOutOfRangeIsRefusedAndFarWarns) {
    expect_refused(R"({"mag": {"declination_rad": 12}})",
                   "params.json: mag.declination_rad = 12 is outside [-3.1416, 3.1416] rad");
    expect_refused(R"({"mag": {"method": 4}})", "params.json: mag.method = 4 is outside [0, 3]");
    expect_refused(R"({"mag": {"window_steps": 17}})", "params.json: mag.window_steps = 17 is outside [1, 16] steps");
    expect_refused(R"({"mag": {"min_field_ut": 80, "max_field_ut": 60}})",
                   "params.json: mag.min_field_ut = 80 is not below mag.max_field_ut = 60");
    expect_warns(R"({"mag": {"declination_rad": 1.0}})",
                 "params.json: mag.declination_rad = 1 is far from the validated values [-0.5236, 0.5236] rad");
}

TEST(ConfigRanges, ZaruAndAlignmentOutOfRangeIsRefusedAndFarWarns) {
    expect_refused(R"({"zaru_gate_rad_s": 2})", "params.json: zaru_gate_rad_s = 2 is outside [0, 0.5] rad/s");
    expect_refused(R"({"zaru_sigma_1s_rad_s": -0.1})", "params.json: zaru_sigma_1s_rad_s = -0.1 is outside [0, 0.1] rad/s");
    expect_refused(R"({"align_s": 100})", "params.json: align_s = 100 is outside [0.02, 30] s");
    expect_refused(R"({"gyro_bias_prior_rad_s": -1})", "params.json: gyro_bias_prior_rad_s = -1 is outside [0, 0.5] rad/s");
    expect_warns(R"({"align_s": 10})", "params.json: align_s = 10 is far from the validated values [0.2, 5] s");
    expect_warns(R"({"zaru_block_s": 0.5})", "params.json: zaru_block_s = 0.5 is far from the validated values [0.01, 0.2] s");
}

TEST(ConfigRanges, ZuptFloorSigmaGainOutOfRangeIsRefusedAndFarWarns) {
    expect_refused(R"({"zupt_floor_sigma_gain": -1})", "params.json: zupt_floor_sigma_gain = -1 is outside [0, 10000]");
    expect_refused(R"({"zupt_floor_sigma_gain": 20000})",
                   "params.json: zupt_floor_sigma_gain = 20000 is outside [0, 10000]");
    expect_warns(R"({"zupt_floor_sigma_gain": 5000})",
                 "params.json: zupt_floor_sigma_gain = 5000 is far from the validated values [0, 1000]");
}

TEST(ConfigRanges, HeightOutOfRangeIsRefusedAndFarWarns) {
    expect_refused(R"({"height": {"level_slope_max": -1}})", "params.json: height.level_slope_max = -1 is outside [0, 0.5] m/m");
    expect_refused(R"({"height": {"ramp_confirm_steps": 0}})",
                   "params.json: height.ramp_confirm_steps = 0 is outside [1, 8] steps");
    expect_refused(R"({"height": {"ramp_confirm_steps": 9}})",
                   "params.json: height.ramp_confirm_steps = 9 is outside [1, 8] steps");
    expect_warns(R"({"height": {"ramp_confirm_steps": 5}})",
                 "params.json: height.ramp_confirm_steps = 5 is far from the validated values [1, 3] steps");
}

TEST(ConfigRanges, RecordingNoiseBlockIsCheckedToo) {
    nav::NavConfig cfg;
    try {
        config::apply_recording_noise(R"({"noise": {"gyro_noise_rad_s": 1e300}})", "rec.lcm: INSOLE_INFO json", cfg);
        FAIL() << "no exception";
    } catch (const ConfigError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("rec.lcm: INSOLE_INFO json: noise.gyro_noise_rad_s = 1e300 is outside [1e-5, 1]", 0), 0u)
            << e.what();
    }
}

TEST(ConfigRanges, NonFiniteWrongTypeAndUnknownKeyGetClearErrors) {
    nav::NavConfig cfg;
    const auto text_error = [&](const std::string& text) {
        try {
            config::apply_config_text(text, "params.json", cfg);
        } catch (const ConfigError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_TRUE(has_substr(text_error(R"({"shoe": {"gamma": NaN}})"), "NaN and Infinity are not JSON numbers"));
    EXPECT_TRUE(has_substr(text_error(R"({"shoe": {"gamma": Infinity}})"), "NaN and Infinity are not JSON numbers"));
    EXPECT_TRUE(has_substr(text_error(R"({"shoe": {"gamma": 1e999}})"), "numbers must be finite doubles"));
    // A NaN can still reach apply_json from code (nlohmann holds one): named, not a range.
    json j;
    j["shoe"]["gamma"] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(error_of(j), "params.json: shoe.gamma = nan is not a finite number (valid: [100, 1e8])");
    EXPECT_EQ(error_of(json::parse(R"({"mag": {"gamma": "7.5"}})")), "params.json: key 'mag.gamma' must be a number, got string");
    EXPECT_EQ(error_of(json::parse(R"({"mag": {"gama": 7.5}})")), "params.json: unknown key 'mag.gama'");
}

std::string calib_error(const std::string& text, Warnings* w = nullptr) {
    (void)w;
    try {
        config::parse_mag_calibration(text, "calib.json");
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

TEST(ConfigRanges, CalibJsonOutOfRangeIsRefusedAndFarWarns) {
    EXPECT_EQ(calib_error(R"({"format":"insole-magcal/1","kind":"planar","offset_ut":[9000,0],"matrix":[1,0,0,1]})"),
              "calib.json: invalid calibration file: offset_ut[0] = 9000 is outside [-5000, 5000] uT ('insole config "
              "--ranges' lists every parameter)");
    EXPECT_EQ(calib_error(R"({"format":"insole-magcal/1","kind":"planar","offset_ut":[0,0],"matrix":[1,0,0,-50]})"),
              "calib.json: invalid calibration file: matrix[3] = -50 is outside [-10, 10] ('insole config --ranges' "
              "lists every parameter)");
    EXPECT_EQ(calib_error(R"({"format":"insole-magcal/1","kind":"planar","offset_ut":[0,0],"matrix":[1,0,0,1],"ofset_ut":[1,1]})"),
              "calib.json: invalid calibration file: unknown key \"ofset_ut\"");
    Warnings w;
    EXPECT_EQ(calib_error(R"({"format":"insole-magcal/1","kind":"planar","offset_ut":[400,0],"matrix":[1,0,0,1]})"), "");
    ASSERT_EQ(w.list.size(), 1u) << w.all();
    EXPECT_EQ(w.list[0], "calib.json: calibration offset_ut[0] = 400 is far from the validated values [-300, 300] uT; "
                         "results there are untested");
}

TEST(ConfigRanges, RateWarnings) {
    const nav::NavConfig cfg;
    EXPECT_TRUE(config::rate_warnings(cfg, 200.0, "r").empty());
    EXPECT_TRUE(config::rate_warnings(cfg, 400.0, "r").empty());
    // 60 Hz: the 35 ms SHOE window is 2 samples = 33 ms (-5 %): no warning; a 20 ms window
    // cannot be shorter than those 2 samples.
    EXPECT_TRUE(config::rate_warnings(cfg, 60.0, "r").empty());
    nav::NavConfig short_window;
    short_window.shoe.window_s = 0.02;
    const auto w60 = config::rate_warnings(short_window, 60.0, "r");
    ASSERT_EQ(w60.size(), 1u);
    EXPECT_EQ(w60[0], "r: input rate 60 Hz: shoe.window_s = 0.02 s is 2 samples = 0.033 s here (+67 %)");
    const auto w40 = config::rate_warnings(cfg, 40.0, "r");
    ASSERT_GE(w40.size(), 1u);
    EXPECT_EQ(w40[0], "r: input rate 40 Hz is outside the validated 50-1000 Hz; detector windows and noise figures are "
                      "untested there");
    EXPECT_TRUE(has_substr(config::rate_warnings(cfg, 2000.0, "r")[0], "outside the validated 50-1000 Hz"));
    EXPECT_TRUE(has_substr(config::rate_warnings(cfg, 10.0, "r").back(), "max_dt_s = 0.1 s is not above 1.5 sample periods"));
}

}  // namespace
}  // namespace insole::test
