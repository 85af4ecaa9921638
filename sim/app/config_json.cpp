#include "config_json.hpp"

#include "config_ranges.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace insole::config {
namespace {

using nlohmann::json;

// The one list of fields, walked by both the writer and the reader. Tripwire: a field added to
// or removed from the structs changes their size; then update the lists below and the counts.
static_assert(sizeof(nav::SensorNoise) == 4 * sizeof(double), "SensorNoise changed: update visit()");
static_assert(sizeof(nav::ShoeConfig) == 12 * sizeof(double) + sizeof(double) /* bool, padded */,
              "ShoeConfig changed: update visit()");
static_assert(sizeof(nav::MagConfig) == 3 * sizeof(std::uint32_t) + 4 /* two bools, padded */ + 19 * sizeof(double) +
                                            sizeof(double) /* gradient_term, padded */ +
                                            sizeof(double) /* consistency_window, padded */,
              "MagConfig changed: update visit()");
static_assert(sizeof(nav::NavConfig) == sizeof(nav::SensorNoise) + sizeof(nav::ShoeConfig) + 24 * sizeof(double) +
                                            sizeof(double) /* uint32, padded */ +
                                            sizeof(double) /* zupt_sigma_newest, padded */ +
                                            sizeof(nav::MagConfig) + sizeof(nav::HeightConfig),
              "NavConfig changed: update visit()");
static_assert(sizeof(nav::HeightConfig) == 8 /* aid, padded */ + 5 * sizeof(double) +
                                               8 /* ramp_confirm_steps, padded */ + sizeof(nav::FloorHeights) +
                                               2 * sizeof(std::uint32_t) + 3 * sizeof(double) +
                                               8 /* lift_detect, padded */ + 6 * sizeof(double),
              "HeightConfig changed: update visit()");

template <typename V> void visit(nav::SensorNoise& n, V& v) {
    v.field("gyro_noise_rad_s", n.gyro_noise_rad_s);
    v.field("accel_noise_m_s2", n.accel_noise_m_s2);
    v.field("gyro_bias_rw_rad_s2", n.gyro_bias_rw_rad_s2);
    v.field("accel_bias_rw_m_s3", n.accel_bias_rw_m_s3);
}

template <typename V> void visit(nav::ShoeConfig& s, V& v) {
    v.field("window_s", s.window_s);
    v.field("sigma_a_m_s2", s.sigma_a_m_s2);
    v.field("sigma_w_rad_s", s.sigma_w_rad_s);
    v.field("gamma", s.gamma);
    v.field("adaptive", s.adaptive);
    v.field("swing_ref", s.swing_ref);
    v.field("exponent", s.exponent);
    v.field("gamma_min", s.gamma_min);
    v.field("gamma_max", s.gamma_max);
    v.field("swing_decay_s", s.swing_decay_s);
    v.field("floor_factor", s.floor_factor);
    v.field("valley_ratio", s.valley_ratio);
    v.field("min_stance_s", s.min_stance_s);
}

template <typename V> void visit(nav::MagConfig& m, V& v) {
    v.field("method", m.method);
    v.field("window_steps", m.window_steps);
    v.field("min_samples", m.min_samples);
    v.field("level_with_ekf", m.level_with_ekf);
    v.field("stance_tail_s", m.stance_tail_s);
    v.field("declination_rad", m.declination_rad);
    v.field("offset_sigma_rad", m.offset_sigma_rad);
    v.field("min_field_ut", m.min_field_ut);
    v.field("max_field_ut", m.max_field_ut);
    v.field("sigma_psi_rad", m.sigma_psi_rad);
    v.field("sigma_incl_rad", m.sigma_incl_rad);
    v.field("sigma_mag_ut", m.sigma_mag_ut);
    v.field("gamma", m.gamma);
    v.field("gradient_term", m.gradient_term);
    v.field("sigma_grad_ut", m.sigma_grad_ut);
    v.field("qsf_mag_rate_ut", m.qsf_mag_rate_ut);
    v.field("iqsf_mag_rate_ut", m.iqsf_mag_rate_ut);
    v.field("iqsf_heading_rate_rad", m.iqsf_heading_rate_rad);
    v.field("iqsf_gyro_rate_rad", m.iqsf_gyro_rate_rad);
    v.field("heading_sigma_rad", m.heading_sigma_rad);
    v.field("gate_chi2", m.gate_chi2);
    v.field("consistency_window", m.consistency_window);
    v.field("consistency_sigma_rad", m.consistency_sigma_rad);
    v.field("consistency_suspend", m.consistency_suspend);
    v.field("consistency_resume", m.consistency_resume);
    v.field("initial_heading_from_mag", m.initial_heading_from_mag);
}

template <typename V> void visit(nav::HeightConfig& h, V& v) {
    v.field("aid", h.aid);
    v.field("level_slope_max", h.level_slope_max);
    v.field("level_min_run_m", h.level_min_run_m);
    v.field("level_sigma_m", h.level_sigma_m);
    v.field("stair_min_rise_m", h.stair_min_rise_m);
    v.field("stair_min_slope", h.stair_min_slope);
    v.field("ramp_confirm_steps", h.ramp_confirm_steps);
    v.field("floor_heights_m", h.floor_heights_m);
    v.field("start_floor", h.start_floor);
    v.field("floor_min_steps", h.floor_min_steps);
    v.field("storey_m", h.storey_m);
    v.field("floor_snap_m", h.floor_snap_m);
    v.field("floor_snap_sigmas", h.floor_snap_sigmas);
    v.field("lift_detect", h.lift_detect);
    v.field("lift_min_stance_s", h.lift_min_stance_s);
    v.field("lift_accel_m_s2", h.lift_accel_m_s2);
    v.field("lift_tau_s", h.lift_tau_s);
    v.field("lift_stop_m_s", h.lift_stop_m_s);
    v.field("lift_settle_s", h.lift_settle_s);
    v.field("lift_max_s", h.lift_max_s);
}

template <typename V> void visit(nav::NavConfig& c, V& v) {
    v.field("gravity_m_s2", c.gravity_m_s2);
    v.object("noise", c.noise);
    v.object("shoe", c.shoe);
    v.field("zupt_sigma_m_s", c.zupt_sigma_m_s);
    v.field("zupt_sigma_gain", c.zupt_sigma_gain);
    v.field("zupt_sigma_newest", c.zupt_sigma_newest);
    v.field("zupt_floor_sigma_gain", c.zupt_floor_sigma_gain);
    v.field("zaru_sigma_1s_rad_s", c.zaru_sigma_1s_rad_s);
    v.field("zaru_gate_rad_s", c.zaru_gate_rad_s);
    v.field("zaru_block_s", c.zaru_block_s);
    v.field("init_att_rp_rad", c.init_att_rp_rad);
    v.field("init_att_yaw_rad", c.init_att_yaw_rad);
    v.field("init_pos_m", c.init_pos_m);
    v.field("init_vel_m_s", c.init_vel_m_s);
    v.field("init_gyro_bias_rad_s", c.init_gyro_bias_rad_s);
    v.field("init_accel_bias_m_s2", c.init_accel_bias_m_s2);
    v.field("align_s", c.align_s);
    v.field("gyro_bias_prior_rad_s", c.gyro_bias_prior_rad_s);
    v.field("align_block_s", c.align_block_s);
    v.field("align_rate_sigmas", c.align_rate_sigmas);
    v.field("align_max_s", c.align_max_s);
    v.field("initial_yaw_rad", c.initial_yaw_rad);
    v.field("step_min_swing_s", c.step_min_swing_s);
    v.field("false_stance_swing_s", c.false_stance_swing_s);
    v.field("false_stance_speed_m_s", c.false_stance_speed_m_s);
    v.field("false_stance_confirm_s", c.false_stance_confirm_s);
    v.field("max_dt_s", c.max_dt_s);
    v.field("reorthonormalize_every", c.reorthonormalize_every);
    v.object("mag", c.mag);
    v.object("height", c.height);
}

class Writer {
public:
    explicit Writer(json& j) : j_(j) {}
    template <typename T> void field(const char* name, const T& x) { j_[name] = x; }
    void field(const char* name, const nav::FloorHeights& f) {
        json a = json::array();
        for (std::uint32_t i = 0; i < f.count; ++i) a.push_back(f.m[i]);
        j_[name] = a;
    }
    template <typename T> void object(const char* name, T& sub) {
        Writer w(j_[name] = json::object());
        visit(sub, w);
    }

private:
    json& j_;
};

class Reader {
public:
    Reader(const json& j, const std::string& source, std::string prefix)
        : j_(j), source_(source), prefix_(std::move(prefix)) {
        if (!j_.is_object())
            throw ConfigError(source_ + ": " + (prefix_.empty() ? std::string("top level")
                                                                 : "key '" + prefix_.substr(0, prefix_.size() - 1) + "'") +
                              " must be a JSON object");
    }

    void field(const char* name, double& x) {
        if (const json* v = take(name)) {
            if (!v->is_number()) wrong_type(name, *v, "a number");
            x = v->get<double>();
            check(name, x);
        }
    }
    void field(const char* name, bool& x) {
        if (const json* v = take(name)) {
            if (!v->is_boolean()) wrong_type(name, *v, "true or false");
            x = v->get<bool>();
        }
    }
    void field(const char* name, std::uint32_t& x) {
        if (const json* v = take(name)) {
            const bool ok = v->is_number_integer() && v->get<std::int64_t>() >= 0 &&
                            v->get<std::uint64_t>() <= std::numeric_limits<std::uint32_t>::max();
            if (!ok) wrong_type(name, *v, "an integer in [0, 4294967295]");
            x = static_cast<std::uint32_t>(v->get<std::uint64_t>());
            check(name, static_cast<double>(x));
        }
    }
    // A list of storey heights: up to kMaxFloors increasing numbers, each in its range row.
    void field(const char* name, nav::FloorHeights& f) {
        if (const json* v = take(name)) {
            if (!v->is_array() || v->size() > static_cast<std::size_t>(nav::kMaxFloors))
                wrong_type(name, *v, "an array of at most 8 storey heights in metres");
            nav::FloorHeights out;
            for (std::size_t i = 0; i < v->size(); ++i) {
                const json& e = (*v)[i];
                const std::string item = std::string(name) + "[" + std::to_string(i) + "]";
                if (!e.is_number()) wrong_type(item.c_str(), e, "a number");
                out.m[i] = e.get<double>();
                check(name, out.m[i], item);
                if (i > 0 && !(out.m[i] > out.m[i - 1]))
                    throw ConfigError(source_ + ": key '" + prefix_ + item + "' = " + format_number(out.m[i]) +
                                      " is not above the storey below it (" + format_number(out.m[i - 1]) +
                                      "): give the heights in increasing order");
            }
            out.count = static_cast<std::uint32_t>(v->size());
            f = out;
        }
    }
    template <typename T> void object(const char* name, T& sub) {
        if (const json* v = take(name)) {
            Reader r(*v, source_, prefix_ + name + ".");
            visit(sub, r);
            r.reject_unknown();
        }
    }

    void reject_unknown() const {
        for (auto it = j_.begin(); it != j_.end(); ++it)
            if (used_.count(it.key()) == 0) throw ConfigError(source_ + ": unknown key '" + prefix_ + it.key() + "'");
    }

private:
    // The key's row of the one range table (param_ranges.json): refused outside it, a warning
    // far from the validated values. Every numeric field has a row (ConfigRanges tests).
    void check(const char* name, double x, const std::string& shown = "") const {
        const std::string key = prefix_ + name;
        const ParamRange* r = find_param_range("config", key);
        if (r == nullptr) throw ConfigError(source_ + ": key '" + key + "' has no range (internal: add it to param_ranges.json)");
        const std::string w = check_param(*r, x, source_, shown.empty() ? key : prefix_ + shown);
        if (!w.empty()) warn(w);
    }
    const json* take(const char* name) {
        const auto it = j_.find(name);
        if (it == j_.end()) return nullptr;
        used_.insert(name);
        return &*it;
    }
    [[noreturn]] void wrong_type(const char* name, const json& v, const char* want) const {
        throw ConfigError(source_ + ": key '" + prefix_ + name + "' must be " + want + ", got " +
                          (v.is_number() ? std::string("number ") + v.dump() : std::string(v.type_name())));
    }

    const json& j_;
    std::string source_;
    std::string prefix_;
    std::set<std::string> used_;
};

json parse(const std::string& text, const std::string& source) {
    try {
        return json::parse(text);
    } catch (const json::out_of_range& e) {  // a number like 1e999
        throw ConfigError(source + ": invalid JSON: " + e.what() + " (numbers must be finite doubles)");
    } catch (const json::exception& e) {
        std::string hint;
        for (const char* word : {"NaN", "nan", "Infinity", "inf"})
            if (text.find(word) != std::string::npos) hint = " (NaN and Infinity are not JSON numbers: give a finite number)";
        throw ConfigError(source + ": invalid JSON: " + e.what() + hint);
    }
}

// Relations between fields, checked on the result of each overlay.
void check_relations(const nav::NavConfig& c, const std::string& source) {
    if (c.shoe.gamma_min > c.shoe.gamma_max)
        throw ConfigError(source + ": shoe.gamma_min = " + format_number(c.shoe.gamma_min) +
                          " exceeds shoe.gamma_max = " + format_number(c.shoe.gamma_max));
    if (c.height.floor_heights_m.count > 0 && c.height.start_floor >= c.height.floor_heights_m.count)
        throw ConfigError(source + ": height.start_floor = " + std::to_string(c.height.start_floor) +
                          " is not a floor of height.floor_heights_m (" + std::to_string(c.height.floor_heights_m.count) +
                          " given, numbered from 0)");
    if (c.height.floor_heights_m.count == 1)
        throw ConfigError(source + ": height.floor_heights_m has one storey; give at least two (or none)");
    if (!(c.mag.min_field_ut < c.mag.max_field_ut))
        throw ConfigError(source + ": mag.min_field_ut = " + format_number(c.mag.min_field_ut) +
                          " is not below mag.max_field_ut = " + format_number(c.mag.max_field_ut));
}

}  // namespace

json to_json(const nav::NavConfig& cfg) {
    json j = json::object();
    nav::NavConfig copy = cfg;
    Writer w(j);
    visit(copy, w);
    return j;
}

void apply_json(const json& j, const std::string& source, nav::NavConfig& cfg) {
    nav::NavConfig result = cfg;  // all or nothing: cfg is unchanged when the overlay is refused
    Reader r(j, source, "");
    visit(result, r);
    r.reject_unknown();
    // A site file that knows the declination starts the heading offset from it, with the site
    // figure's uncertainty, unless it says otherwise.
    if (const auto m = j.find("mag"); m != j.end() && m->is_object() && m->contains("declination_rad") &&
                                      !m->contains("offset_sigma_rad"))
        result.mag.offset_sigma_rad = nav::kOffsetSigmaSiteRad;
    check_relations(result, source);
    cfg = result;
}

void apply_config_file(const std::string& path, nav::NavConfig& cfg) {
    std::ifstream in(path);
    if (!in) throw ConfigError(path + ": cannot open for reading");
    std::ostringstream text;
    text << in.rdbuf();
    apply_config_text(text.str(), path, cfg);
}

void apply_config_text(const std::string& text, const std::string& source, nav::NavConfig& cfg) {
    apply_json(parse(text, source), source, cfg);
}

void apply_recording_noise(const std::string& info_json, const std::string& source, nav::NavConfig& cfg) {
    if (info_json.empty()) return;
    const json j = parse(info_json, source);
    if (!j.is_object()) throw ConfigError(source + ": top level must be a JSON object");
    if (const auto it = j.find("noise"); it != j.end()) apply_json(json{{"noise", *it}}, source, cfg);
    // The descriptor's per-sensor gyro bias prior (tools/datasets/README.md, key gyro_bias): tight
    // for a sensor that outputs bias-corrected rates.
    if (const auto it = j.find("gyro_bias"); it != j.end()) {
        if (!it->is_object()) throw ConfigError(source + ": \"gyro_bias\" must be an object");
        if (const auto p = it->find("prior_rad_s"); p != it->end())
            apply_json(json{{"gyro_bias_prior_rad_s", *p}}, source + ": gyro_bias", cfg);
    }
}

nav::MagCalibration<double> parse_mag_calibration(const std::string& text, const std::string& source) {
    const auto j = nlohmann::json::parse(text, nullptr, false);
    const auto bad = [&](const std::string& why) { return ConfigError(source + ": invalid calibration file: " + why); };
    if (j.is_discarded()) throw bad("not JSON");
    if (!j.is_object() || !j.contains("format") || j["format"] != kMagCalibFormat)
        throw bad(std::string("\"format\" must be \"") + kMagCalibFormat + "\"");
    const auto numbers = [&](const char* key, std::size_t n, double* out) {
        if (!j.contains(key) || !j[key].is_array() || j[key].size() != n) throw bad(std::string("\"") + key + "\" must be an array of " + std::to_string(n) + " numbers");
        for (std::size_t i = 0; i < n; ++i) {
            if (!j[key][i].is_number()) throw bad(std::string("\"") + key + "\" must hold numbers");
            out[i] = j[key][i].get<double>();
            if (!std::isfinite(out[i])) throw bad(std::string("\"") + key + "\" holds a non-finite value");
            // Each element against its row of the range table (param_ranges.json, block "calib").
            const std::string w = check_param(*find_param_range("calib", key), out[i], source + ": invalid calibration file",
                                              std::string(key) + "[" + std::to_string(i) + "]");
            if (!w.empty()) warn(source + ": calibration " + w.substr(w.find(": invalid calibration file: ") + 28));
        }
    };
    // The keys 'insole calibrate' writes; anything else is a typo or another file.
    static const char* const kKnown[] = {"format", "kind", "offset_ut", "matrix", "method", "a_ut", "b_ut", "angle_rad",
                                         "stances", "samples", "heading_coverage_deg", "horizontal_radius_ut",
                                         "radius_residual_rms_ut", "radius_residual_pct", "expected_heading_error_deg",
                                         "gyro_heading_error_deg", "recording",
                                         "truth_heading_error"};
    for (auto it = j.begin(); it != j.end(); ++it)
        if (std::find(std::begin(kKnown), std::end(kKnown), it.key()) == std::end(kKnown))
            throw bad("unknown key \"" + it.key() + "\"");
    if (!j.contains("kind") || !j["kind"].is_string()) throw bad("\"kind\" must be \"planar\" or \"spatial\"");
    const std::string kind = j["kind"].get<std::string>();
    nav::MagCalibration<double> c;
    if (kind == "planar") {
        double o[2], m[4];
        numbers("offset_ut", 2, o);
        numbers("matrix", 4, m);
        c.planar = true;
        c.offset2 << o[0], o[1];
        c.matrix2 << m[0], m[1], m[2], m[3];
        if (!(std::fabs(c.matrix2.determinant()) > 1e-6)) throw bad("\"matrix\" is singular");
    } else if (kind == "spatial") {
        double o[3], m[9];
        numbers("offset_ut", 3, o);
        numbers("matrix", 9, m);
        c.spatial = true;
        c.offset3 << o[0], o[1], o[2];
        c.matrix3 << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
        if (!(std::fabs(c.matrix3.determinant()) > 1e-9)) throw bad("\"matrix\" is singular");
    } else {
        throw bad("\"kind\" must be \"planar\" or \"spatial\", got \"" + kind + "\"");
    }
    return c;
}

bool recording_mag_factory_calibrated(const std::string& info_json, const std::string& source) {
    if (info_json.empty()) return false;
    const json j = parse(info_json, source);
    const auto it = j.is_object() ? j.find("mag_calibration") : j.end();
    if (it == j.end()) return false;
    const auto f = it->is_object() ? it->find("factory") : it->end();
    if (f == it->end() || !f->is_boolean())
        throw ConfigError(source + ": \"mag_calibration\" must be an object {\"factory\": true|false}");
    return f->get<bool>();
}

MagCalibrationChoice choose_mag_calibration(const std::optional<std::string>& calib, const std::string& info_json,
                                            const std::string& source, nav::NavConfig& cfg) {
    MagCalibrationChoice c;
    c.requested_method = cfg.mag.method;
    if (calib && *calib != "identity") {
        c.cal = load_mag_calibration(*calib);
        return c;
    }
    if (calib) {
        c.note = "magnetometer: the raw field (--calib identity)";
    } else if (recording_mag_factory_calibrated(info_json, source)) {
        c.note = "magnetometer: calibrated at the source (the recording's mag_calibration.factory)";
    } else if (cfg.mag.method != 0) {
        cfg.mag.method = 0;
        c.aid_off = true;
        c.note = "heading aid off: no magnetometer calibration (give --calib CALIB.json from 'insole calibrate', or "
                 "--calib identity for the raw field); the track is pure ZUPT's";
    }
    return c;
}

nav::MagCalibration<double> load_mag_calibration(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw ConfigError(path + ": cannot open the calibration file");
    std::ostringstream text;
    text << in.rdbuf();
    return parse_mag_calibration(text.str(), path);
}

}  // namespace insole::config
