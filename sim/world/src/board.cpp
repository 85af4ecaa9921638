#include "insole/world/board.hpp"

#include "insole/nav/angles.hpp"
#include "insole/world/error.hpp"
#include "insole/world/scenario.hpp"
#include "json_fields.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <fstream>

namespace insole::world {
namespace {

using detail::Fields;

Mat3d to_mat(const Eigen::Matrix3d& m) {
    Mat3d o{};
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) o[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] = m(r, c);
    return o;
}

Mat3d read_matrix(const Fields& f, const std::string& key, double lo, double hi) {
    const auto& v = f.raw(key);
    if (!v.is_array() || v.size() != 3) f.fail(key, "must be a 3x3 array of rows");
    Mat3d m{};
    for (std::size_t r = 0; r < 3; ++r) {
        if (!v[r].is_array() || v[r].size() != 3) f.fail(key, "row " + std::to_string(r) + " must have 3 numbers");
        for (std::size_t c = 0; c < 3; ++c) {
            if (!v[r][c].is_number()) f.fail(key, "element [" + std::to_string(r) + "][" + std::to_string(c) + "] must be a number");
            const double x = v[r][c].get<double>();
            if (!std::isfinite(x) || x < lo || x > hi)
                f.fail(key, "element [" + std::to_string(r) + "][" + std::to_string(c) + "] out of range");
            m[r][c] = x;
        }
    }
    return m;
}

Eigen::Matrix3d eig(const Mat3d& m) {
    Eigen::Matrix3d e;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) e(r, c) = m[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
    return e;
}

void check_rotation(const Fields& f, const std::string& key, const Mat3d& m) {
    const Eigen::Matrix3d e = eig(m);
    if ((e.transpose() * e - Eigen::Matrix3d::Identity()).norm() > 1e-6 || e.determinant() < 0.0)
        f.fail(key, "is not a rotation matrix (orthonormal, determinant +1)");
}

std::array<int, 3> read_asa(const Fields& f) {
    const auto a = f.vec3("asa", {128, 128, 128}, 0, 255);
    std::array<int, 3> o{};
    for (std::size_t i = 0; i < 3; ++i) {
        if (a[i] != std::floor(a[i])) f.fail("asa", "must hold integers 0..255");
        o[i] = static_cast<int>(a[i]);
    }
    return o;
}

int read_choice(const Fields& f, const std::string& key, int fallback, std::initializer_list<int> allowed) {
    const long long v = f.integer(key, fallback, 0, 100000);
    for (int a : allowed)
        if (v == a) return a;
    std::string list;
    for (int a : allowed) list += (list.empty() ? "" : ", ") + std::to_string(a);
    f.fail(key, "must be one of " + list + " (got " + std::to_string(v) + ")");
}

Board parse_board(const nlohmann::json& j, const std::string& source) {
    const Fields f(j, source, "");
    const std::string format = f.string("format");
    if (format != kBoardFormat) f.fail("format", "unsupported '" + format + "' (expected " + kBoardFormat + ")");
    Board b;
    b.source = source;
    b.name = f.string("name");
    f.string("description", "");
    b.accel_range_g = read_choice(f, "accel_range_g", 16, {2, 4, 8, 16});
    b.gyro_range_dps = read_choice(f, "gyro_range_dps", 2000, {250, 500, 1000, 2000});
    const auto& imus = f.array("imus");
    if (imus.size() != static_cast<std::size_t>(nav::kArrayImuCount))
        f.fail("imus", "must list exactly " + std::to_string(nav::kArrayImuCount) + " IMUs (got " +
                           std::to_string(imus.size()) + ")");
    for (std::size_t i = 0; i < imus.size(); ++i) {
        const Fields m = f.element_object("imus", i);
        BoardImu& imu = b.imus[i];
        imu.position_m = m.vec3("position_m", -0.3, 0.3);
        const std::string mounting = m.string("mounting");
        if (mounting == "top") {
            imu.mounting_bs = to_mat(Eigen::Matrix3d::Identity());
        } else if (mounting == "bottom") {
            imu.mounting_bs = to_mat(nav::upside_down_about_x<double>());
        } else {
            m.fail("mounting", "must be 'top' or 'bottom' (got '" + mounting + "')");
        }
        imu.asa = read_asa(m);
        imu.hard_iron_ut = m.vec3("hard_iron_ut", {0, 0, 0}, -2000.0, 2000.0);
        imu.soft_iron = m.has("soft_iron") ? read_matrix(m, "soft_iron", -3.0, 3.0) : to_mat(Eigen::Matrix3d::Identity());
        if (std::fabs(eig(imu.soft_iron).determinant()) < 0.1) m.fail("soft_iron", "is (nearly) singular");
        m.done();
    }
    if (f.has("sensor_model")) {
        const Fields s = f.object("sensor_model");
        SensorErrorModel& e = b.model;
        e.gyro_noise_dps_rthz = s.number("gyro_noise_dps_rthz", e.gyro_noise_dps_rthz, 0.0, 1.0);
        e.accel_noise_ug_rthz = s.number("accel_noise_ug_rthz", e.accel_noise_ug_rthz, 0.0, 1e5);
        e.gyro_turn_on_bias_dps = s.number("gyro_turn_on_bias_dps", e.gyro_turn_on_bias_dps, 0.0, 20.0);
        e.accel_turn_on_bias_mg = s.number("accel_turn_on_bias_mg", e.accel_turn_on_bias_mg, 0.0, 500.0);
        e.gyro_bias_instability_dps = s.number("gyro_bias_instability_dps", e.gyro_bias_instability_dps, 0.0, 1.0);
        e.accel_bias_instability_ug = s.number("accel_bias_instability_ug", e.accel_bias_instability_ug, 0.0, 1e4);
        e.bias_correlation_s = s.number("bias_correlation_s", e.bias_correlation_s, 0.1, 1e6);
        e.scale_error = s.number("scale_error", e.scale_error, 0.0, 0.1);
        e.misalignment_rad = s.number("misalignment_rad", e.misalignment_rad, 0.0, 0.1);
        e.mag_noise_ut = s.number("mag_noise_ut", e.mag_noise_ut, 0.0, 50.0);
        s.done();
    }
    if (f.has("timing")) {
        const Fields s = f.object("timing");
        BoardTiming& t = b.timing;
        t.accel_delay_s = s.number("accel_delay_ms", 0.0, 0.0, 5.0) * 1e-3;
        t.gyro_delay_s = s.number("gyro_delay_ms", 0.0, 0.0, 5.0) * 1e-3;
        if (std::fabs(t.gyro_delay_s - t.accel_delay_s) > 2e-3)
            s.fail("gyro_delay_ms", "differs from accel_delay_ms by more than 2 ms (the sample interpolation's reach)");
        t.output_rate_hz = s.number("output_rate_hz", 0.0, 0.0, 8000.0);
        if (t.output_rate_hz > 0.0 && t.output_rate_hz < 250.0)
            s.fail("output_rate_hz", "must be 0 (none) or at least 250 Hz (a sample up to 4 ms old)");
        t.oscillator_std = s.number("oscillator_std", 0.0, 0.0, 0.05);
        t.read_skew_s = s.number("read_skew_us", 0.0, 0.0, 100.0) * 1e-6;
        t.jitter_s = s.number("jitter_us", 0.0, 0.0, 200.0) * 1e-6;
        s.done();
    }
    f.done();
    return b;
}

}  // namespace

double accel_lsb_per_g(int range_g) { return 32768.0 / range_g; }

nav::SensorNoise filter_noise(const Board& b) {
    const SensorErrorModel& m = b.model;
    const double deg = nav::kPi / 180.0;
    const double g0 = 9.80665;
    // A floor, so a board file without in-run instability still lets the filter move its bias.
    const double min_rw = 1e-7;
    const double per_sqrt_s = std::sqrt(2.0 / m.bias_correlation_s) / std::sqrt(static_cast<double>(nav::kArrayImuCount));
    nav::SensorNoise n;
    n.gyro_bias_rw_rad_s2 = std::fmax(min_rw, m.gyro_bias_instability_dps * deg * per_sqrt_s);
    n.accel_bias_rw_m_s3 = std::fmax(min_rw, m.accel_bias_instability_ug * 1e-6 * g0 * per_sqrt_s);
    return n;
}

double gyro_lsb_per_dps(int range_dps) {
    switch (range_dps) {  // MPU9250 datasheet table (not 32768/range, which is 16.384 at 2000)
        case 250: return 131.0;
        case 500: return 65.5;
        case 1000: return 32.8;
        default: return 16.4;
    }
}

Board load_board(const std::string& name_or_path) {
    const bool is_path = name_or_path.find('/') != std::string::npos ||
                         (name_or_path.size() > 5 && name_or_path.substr(name_or_path.size() - 5) == ".json");
    const std::string path = is_path ? name_or_path : board_dir() + "/" + name_or_path + ".json";
    if (!is_path && !std::ifstream(path)) throw WorldError("unknown board '" + name_or_path + "' (no " + path + ")");
    return parse_board(detail::read_json_file(path), path);
}

Board parse_board_text(const std::string& json_text, const std::string& source) {
    return parse_board(detail::parse_json_text(json_text, source), source);
}

nlohmann::json board_info_json(const Board& b) {
    nlohmann::json imus = nlohmann::json::array();
    for (const auto& imu : b.imus)
        imus.push_back({{"position_m", imu.position_m}, {"mounting_bs", imu.mounting_bs}, {"asa", imu.asa}});
    return {{"format", kBoardFormat}, {"name", b.name}, {"accel_range_g", b.accel_range_g},
            {"gyro_range_dps", b.gyro_range_dps}, {"mag_ut_per_lsb", 0.15}, {"imus", imus}};
}

nav::ArrayFusionConfig<double> fusion_config_from_info(const nlohmann::json& board, const std::string& source) {
    const Fields f(board, source, "board");
    nav::ArrayFusionConfig<double> c;
    f.string("format");
    f.string("name");
    c.accel_lsb_per_g = accel_lsb_per_g(read_choice(f, "accel_range_g", 16, {2, 4, 8, 16}));
    c.gyro_lsb_per_dps = gyro_lsb_per_dps(read_choice(f, "gyro_range_dps", 2000, {250, 500, 1000, 2000}));
    c.mag_ut_per_lsb = f.number("mag_ut_per_lsb", 0.15, 0.01, 1.0);
    const auto& imus = f.array("imus");
    if (imus.size() != static_cast<std::size_t>(nav::kArrayImuCount))
        f.fail("imus", "must list exactly " + std::to_string(nav::kArrayImuCount) + " IMUs");
    for (std::size_t i = 0; i < imus.size(); ++i) {
        const Fields m = f.element_object("imus", i);
        const auto pos = m.vec3("position_m", -0.3, 0.3);
        c.position_b[i] = Eigen::Vector3d(pos[0], pos[1], pos[2]);
        const Mat3d r = read_matrix(m, "mounting_bs", -1.0, 1.0);
        check_rotation(m, "mounting_bs", r);
        c.mounting_bs[i] = eig(r);
        const auto asa = read_asa(m);
        for (std::size_t a = 0; a < 3; ++a) c.asa[i][a] = static_cast<std::uint8_t>(asa[a]);
        m.done();
    }
    f.done();
    return c;
}

}  // namespace insole::world
