#include "insole/world/faults.hpp"

#include "insole/world/error.hpp"
#include "json_fields.hpp"

#include <cmath>
#include <cstdlib>

namespace insole::world {
namespace {

[[noreturn]] void bad(const std::string& spec, const std::string& what) {
    throw WorldError("fault '" + spec + "': " + what);
}

double number(const std::string& spec, std::string text, const char* what, const char* unit) {
    const std::string u(unit);
    if (!u.empty() && text.size() > u.size() && text.compare(text.size() - u.size(), u.size(), u) == 0)
        text.resize(text.size() - u.size());
    char* end = nullptr;
    const double x = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(x) || x < 0.0)
        bad(spec, std::string(what) + " '" + text + "' is not a non-negative number");
    return x;
}

int imu_index(const std::string& spec, const std::string& text) {
    if (text.size() != 1 || text[0] < '0' || text[0] > '7') bad(spec, "IMU index '" + text + "' must be 0-7");
    return text[0] - '0';
}

void add_one(const std::string& spec, FaultPlan& p) {
    const auto colon = spec.find(':');
    if (colon == std::string::npos) bad(spec, "expected KIND:ARGS (dead, stuck, saturated, magabsent, drop, jump, nan, magdisturb, still, spiburst, i2cburst, spigarbage)");
    const std::string kind = spec.substr(0, colon);
    std::string args = spec.substr(colon + 1);
    double until = std::numeric_limits<double>::infinity();
    if (const auto t = args.find('~'); t != std::string::npos) {
        until = number(spec, args.substr(t + 1), "end time", "s");
        args.resize(t);
    }
    std::string what = args, at;
    if (const auto a = args.find('@'); a != std::string::npos) {
        what = args.substr(0, a);
        at = args.substr(a + 1);
    }
    const auto need_at = [&]() {
        if (at.empty()) bad(spec, "needs @T (the start time in s)");
        return number(spec, at, "time", "s");
    };
    if (kind == "dead" || kind == "stuck" || kind == "saturated") {
        ImuFault f;
        f.kind = kind == "dead" ? ImuFault::Kind::Dead : kind == "stuck" ? ImuFault::Kind::Stuck : ImuFault::Kind::Saturated;
        f.imu = imu_index(spec, what);
        f.from_s = need_at();
        f.until_s = until;
        if (f.until_s <= f.from_s) bad(spec, "ends before it starts");
        p.imu.push_back(f);
    } else if (kind == "spiburst" || kind == "i2cburst" || kind == "spigarbage") {
        ImuFault f;
        f.kind = kind == "spiburst"   ? ImuFault::Kind::SpiBurst
                 : kind == "i2cburst" ? ImuFault::Kind::I2cBurst
                                      : ImuFault::Kind::SpiGarbage;
        f.imu = imu_index(spec, what);
        std::string len = "0.1s";
        if (const auto c = at.find(':'); c != std::string::npos) {
            len = at.substr(c + 1);
            at.resize(c);
            if (until != std::numeric_limits<double>::infinity()) bad(spec, "give either :DURATION or ~T2, not both");
        }
        f.from_s = need_at();
        if (until != std::numeric_limits<double>::infinity()) {
            f.until_s = until;
        } else if (len.size() > 1 && len.back() == 'f') {
            const double n = number(spec, len.substr(0, len.size() - 1), "frame count", "");
            if (n < 1 || n != std::floor(n) || n > 1e7) bad(spec, "frame count must be a positive integer");
            f.frames = static_cast<int>(n);
        } else {
            f.until_s = f.from_s + number(spec, len, "duration", "s");
        }
        if (f.frames == 0 && f.until_s <= f.from_s) bad(spec, "ends before it starts");
        p.imu.push_back(f);
    } else if (kind == "magabsent") {
        ImuFault f;
        f.kind = ImuFault::Kind::MagAbsent;
        f.imu = imu_index(spec, what);
        p.imu.push_back(f);
    } else if (kind == "drop") {
        const double pct = number(spec, what, "percentage", "%");
        if (pct >= 50.0) bad(spec, "drop percentage must be below 50");
        p.drop_fraction = pct / 100.0;
    } else if (kind == "jump") {
        p.jumps.push_back({need_at(), number(spec, what, "jump", "s")});
    } else if (kind == "nan") {
        const double n = number(spec, what, "frame count", "");
        if (n < 1 || n > 10000 || n != std::floor(n)) bad(spec, "frame count must be an integer 1-10000");
        p.nonfinite.push_back({need_at(), static_cast<int>(n)});
    } else if (kind == "magdisturb") {
        std::string w = what;
        if (w.size() > 1 && w.back() == 'm') w.pop_back();
        const auto dash = w.find('-');
        if (dash == std::string::npos) bad(spec, "expected magdisturb:S0-S1 (path metres)");
        FaultPlan::MagDisturbance d{number(spec, w.substr(0, dash), "start", ""), number(spec, w.substr(dash + 1), "end", "")};
        if (d.to_m <= d.from_m) bad(spec, "ends before it starts");
        p.mag_disturbances.push_back(d);
    } else if (kind == "still") {
        p.still_s = number(spec, what, "duration", "s");
        if (p.still_s <= 0.0) bad(spec, "duration must be positive");
        p.still_after_s = (at.empty() || at == "mid") ? -1.0 : number(spec, at, "time", "s");
    } else {
        bad(spec, "unknown kind '" + kind + "' (dead, stuck, saturated, magabsent, drop, jump, nan, magdisturb, still, spiburst, i2cburst, spigarbage)");
    }
    p.specs.push_back(spec);
}

}  // namespace

void add_faults(const std::string& specs, FaultPlan& plan) {
    std::size_t start = 0;
    while (start <= specs.size()) {
        const auto comma = specs.find(',', start);
        const std::string one = specs.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (one.empty()) throw WorldError("fault list '" + specs + "': empty entry");
        add_one(one, plan);
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
}

void load_faults_file(const std::string& path, FaultPlan& plan) {
    const nlohmann::json j = detail::read_json_file(path);
    const detail::Fields f(j, path, "");
    const auto& list = f.array("faults");
    for (std::size_t i = 0; i < list.size(); ++i) {
        if (!list[i].is_string()) f.fail("faults[" + std::to_string(i) + "]", "must be a string SPEC");
        try {
            add_one(list[i].get<std::string>(), plan);
        } catch (const WorldError& e) {
            f.fail("faults[" + std::to_string(i) + "]", e.what());
        }
    }
    f.string("description", "");
    f.done();
}

}  // namespace insole::world
