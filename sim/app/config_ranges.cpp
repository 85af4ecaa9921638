#include "config_ranges.hpp"

#include "config_json.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <map>

namespace insole::config {

extern const char kParamRangesJson[];  // param_ranges.json, generated into param_ranges_text.cpp

namespace {

using nlohmann::json;

std::map<std::string, std::vector<ParamRange>> load_table() {
    const json j = json::parse(kParamRangesJson);  // checked by the ConfigRanges tests
    std::map<std::string, std::vector<ParamRange>> out;
    for (const char* block : {"config", "calib", "descriptor"}) {
        auto& rows = out[block];
        for (const json& e : j.at(block)) {
            ParamRange r;
            r.key = e.at("key").get<std::string>();
            r.unit = e.value("unit", "");
            r.min = e.at("min").get<double>();
            r.max = e.at("max").get<double>();
            r.warn_min = e.at("warn_min").get<double>();
            r.warn_max = e.at("warn_max").get<double>();
            r.has_off = e.contains("off");
            r.off = e.value("off", 0.0);
            r.integer = e.value("integer", false);
            r.why = e.value("why", "");
            rows.push_back(std::move(r));
        }
    }
    return out;
}

const std::map<std::string, std::vector<ParamRange>>& table() {
    static const auto t = load_table();
    return t;
}

WarningSink& sink() {
    static WarningSink s;
    return s;
}

std::string unit_suffix(const ParamRange& r) { return r.unit.empty() ? "" : " " + r.unit; }

}  // namespace

const std::vector<ParamRange>& param_ranges(const std::string& block) {
    static const std::vector<ParamRange> none;
    const auto it = table().find(block);
    return it == table().end() ? none : it->second;
}

const ParamRange* find_param_range(const std::string& block, const std::string& key) {
    for (const auto& r : param_ranges(block))
        if (r.key == key) return &r;
    return nullptr;
}

std::string format_number(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char b[64];
    const double a = std::fabs(v);
    if (v != 0.0 && (a >= 1e5 || a < 1e-3)) {
        std::snprintf(b, sizeof b, "%.6e", v);
        std::string s = b;
        const auto e = s.find('e');
        std::string mant = s.substr(0, e), ex = s.substr(e + 1);
        if (mant.find('.') != std::string::npos) {
            while (mant.back() == '0') mant.pop_back();
            if (mant.back() == '.') mant.pop_back();
        }
        const bool neg = ex[0] == '-';
        std::size_t i = (ex[0] == '-' || ex[0] == '+') ? 1 : 0;
        while (i + 1 < ex.size() && ex[i] == '0') ++i;
        return mant + "e" + (neg ? "-" : "") + ex.substr(i);
    }
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}

std::string check_param(const ParamRange& r, double v, const std::string& source, const std::string& shown_key) {
    const std::string range = "[" + format_number(r.min) + ", " + format_number(r.max) + "]" + unit_suffix(r);
    if (!std::isfinite(v))
        throw ConfigError(source + ": " + shown_key + " = " + format_number(v) + " is not a finite number (valid: " +
                          range + ")");
    if (v < r.min || v > r.max)
        throw ConfigError(source + ": " + shown_key + " = " + format_number(v) + " is outside " + range +
                          " ('insole config --ranges' lists every parameter)");
    if (r.has_off && v == r.off) return "";
    if (v < r.warn_min || v > r.warn_max)
        return source + ": " + shown_key + " = " + format_number(v) + " is far from the validated values [" +
               format_number(r.warn_min) + ", " + format_number(r.warn_max) + "]" + unit_suffix(r) +
               "; results there are untested";
    return "";
}

void set_warning_sink(WarningSink s) { sink() = std::move(s); }

void warn(const std::string& text) {
    if (sink()) {
        sink()(text);
        return;
    }
    std::fprintf(stderr, "insole: warning: %s\n", text.c_str());
}

std::vector<std::string> rate_warnings(const nav::NavConfig& cfg, double rate_hz, const std::string& what) {
    std::vector<std::string> w;
    const std::string head = what + ": input rate " + format_number(rate_hz) + " Hz";
    if (!(rate_hz >= kValidatedRateMinHz && rate_hz <= kValidatedRateMaxHz)) {
        w.push_back(head + " is outside the validated " + format_number(kValidatedRateMinHz) + "-" +
                    format_number(kValidatedRateMaxHz) + " Hz; detector windows and noise figures are untested there");
    }
    if (!(rate_hz > 0.0)) return w;
    // The SHOE window as nav::ShoeDetector sizes it (odd, 3..31 samples; 2 below 71 Hz).
    const long n = nav::shoe_window_samples(cfg.shoe.window_s, rate_hz, 31);
    const double eff = static_cast<double>(n) / rate_hz;
    if (std::fabs(eff - cfg.shoe.window_s) > 0.25 * cfg.shoe.window_s) {
        char b[256];
        std::snprintf(b, sizeof b, ": shoe.window_s = %s s is %ld samples = %.3f s here (%+.0f %%)",
                      format_number(cfg.shoe.window_s).c_str(), n, eff, 100.0 * (eff / cfg.shoe.window_s - 1.0));
        w.push_back(head + b);
    }
    if (!(cfg.max_dt_s > 1.5 / rate_hz))
        w.push_back(head + ": max_dt_s = " + format_number(cfg.max_dt_s) + " s is not above 1.5 sample periods (" +
                    format_number(1.5 / rate_hz) + " s): nearly every sample will count as a gap");
    return w;
}

namespace {

std::string md_block(const char* block, const char* title) {
    std::string s = std::string("\n## ") + title + "\n\n| key | unit | valid | validated (no warning) | why |\n|---|---|---|---|---|\n";
    for (const auto& r : param_ranges(block)) {
        std::string warn_col = "[" + format_number(r.warn_min) + ", " + format_number(r.warn_max) + "]";
        if (r.has_off) warn_col += ", or " + format_number(r.off) + " (off)";
        s += "| `" + r.key + "` | " + r.unit + " | [" + format_number(r.min) + ", " + format_number(r.max) + "] | " +
             warn_col + " | " + r.why + " |\n";
    }
    return s;
}

}  // namespace

std::string ranges_markdown() {
    std::string s =
        "# Parameter ranges\n\n"
        "Generated by `insole config --ranges --markdown` from `sim/app/param_ranges.json`, the one table the\n"
        "tools check against; do not edit by hand. A value outside *valid* is refused by name with its range\n"
        "(`insole` exits 2, `tools/import` exits 2); a value inside it but outside *validated* (far from what\n"
        "the shipped recordings were run with) gets a one-line warning. NaN, infinity, a wrong type and an\n"
        "unknown key are errors too. Booleans (`shoe.adaptive`, `mag.level_with_ekf`,\n"
        "`mag.initial_heading_from_mag`, `mag.gradient_term`) are checked for type only.\n\n"
        "Besides the per-key ranges: `shoe.gamma_min` must not exceed `shoe.gamma_max`, and `mag.min_field_ut`\n"
        "must be below `mag.max_field_ut`. At the input's rate, `insole replay` warns when the rate is outside\n"
        "the validated " +
        format_number(kValidatedRateMinHz) + "-" + format_number(kValidatedRateMaxHz) +
        " Hz, when `shoe.window_s` rounds to a window more than 25 % off (it is an odd\n"
        "3-31 samples), and when `max_dt_s` is not above 1.5 sample periods.\n";
    s += md_block("config", "Navigation config (`--config PARAMS.json`, `insole config --dump`)");
    s += "\nA recording's `noise` block (from its descriptor, in the INSOLE_INFO json) is checked against the\n"
         "`noise.*` rows above, by `tools/import` and again by `insole replay`.\n";
    s += md_block("calib", "Magnetometer calibration (`calib.json`, `insole calibrate -o`, `--calib`)");
    s += "\nEach element of `offset_ut` and `matrix` is checked; the matrix must also be non-singular.\n";
    s += md_block("descriptor", "Importer descriptor (`tools/datasets/NAME.json`, `tools/import`)");
    s += "\n`rate_hz` is checked as given and the rate measured from the time column against the same row.\n";
    return s;
}

std::string ranges_text() {
    std::string s;
    for (const char* block : {"config", "calib", "descriptor"}) {
        s += std::string(block) + ":\n";
        for (const auto& r : param_ranges(block)) {
            char b[512];
            std::snprintf(b, sizeof b, "  %-28s valid [%s, %s]  validated [%s, %s]%s %s\n", r.key.c_str(),
                          format_number(r.min).c_str(), format_number(r.max).c_str(), format_number(r.warn_min).c_str(),
                          format_number(r.warn_max).c_str(), r.has_off ? (" or " + format_number(r.off) + " (off)").c_str() : "",
                          r.unit.c_str());
            s += b;
        }
    }
    return s;
}

}  // namespace insole::config
