// Whole replays through the Navigator: float vs double, and no heap after construction.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include <Eigen/Eigenvalues>

#include "insole/nav/navigator.hpp"
#include "insole/synth/walk.hpp"
#include "nav_sample.hpp"

using namespace insole;

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// Count every global allocation, so the no-heap test covers more than Eigen's own check.
// Not under AddressSanitizer, which owns operator new there (Eigen's check still runs).
#if !defined(__SANITIZE_ADDRESS__)
#define INSOLE_COUNT_ALLOCATIONS 1
void* operator new(std::size_t n) {
    ++g_allocations;
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace {
synth::WalkParams walk_params() {
    synth::WalkParams p;
    p.seconds = 120.0;
    p.heading_rad = 0.7;
    return p;
}
}  // namespace

TEST(ReplayCore, FloatAndDoubleAgreeAndFollowTheTruth) {
    const synth::WalkParams p = walk_params();
    const std::vector<synth::WalkSample> walk = synth::generate_walk(p);
    nav::NavConfig cfg;
    cfg.initial_yaw_rad = p.heading_rad;  // the foot starts facing the walking direction
    nav::Navigator<float> nf(cfg, p.rate_hz);
    nav::Navigator<double> nd(cfg, p.rate_hz);
    nav::NavOutput<float> of;
    nav::NavOutput<double> od;
    double max_diff = 0.0;
    for (const auto& s : walk) {
        ASSERT_TRUE(nf.process(cli::to_nav_sample<float>(s.imu), of));
        ASSERT_TRUE(nd.process(cli::to_nav_sample<double>(s.imu), od));
        max_diff = std::max(max_diff, (of.pos.cast<double>() - od.pos).norm());
    }
    const auto& truth = walk.back().truth;
    const double dist = synth::walk_distance_m(p);
    const double err = std::hypot(od.pos.x() - truth.pos_m[0], od.pos.y() - truth.pos_m[1]);
    RecordProperty("float_double_max_diff_m", std::to_string(max_diff));
    RecordProperty("final_error_m", std::to_string(err));
    // Float's 24-bit mantissa on a ~100 m walk: millimetres, not centimetres.
    EXPECT_LT(max_diff, 0.01) << "float and double diverged";
    EXPECT_LT(err, 0.01 * dist) << "double replay is off the synthetic truth";
    EXPECT_EQ(od.step_count, static_cast<std::uint32_t>(synth::stride_count(p)));
    EXPECT_NEAR(od.distance, dist, 0.01 * dist);
}

TEST(ReplayCore, WholeReplayAllocatesNothingAfterConstruction) {
    const synth::WalkParams p = walk_params();
    const std::vector<synth::WalkSample> walk = synth::generate_walk(p);
    std::vector<nav::ImuSample<float>> in;
    in.reserve(walk.size());
    for (const auto& s : walk) in.push_back(cli::to_nav_sample<float>(s.imu));
    nav::Navigator<float> nav(nav::NavConfig{}, p.rate_hz);
    nav::NavOutput<float> out;
    const long before = g_allocations.load();
#if defined(EIGEN_RUNTIME_NO_MALLOC)
    Eigen::internal::set_is_malloc_allowed(false);  // Eigen asserts on any heap use
#endif
    std::size_t accepted = 0;
    for (const auto& s : in) accepted += nav.process(s, out) ? 1u : 0u;
#if defined(EIGEN_RUNTIME_NO_MALLOC)
    Eigen::internal::set_is_malloc_allowed(true);
#endif
#if defined(INSOLE_COUNT_ALLOCATIONS)
    EXPECT_EQ(g_allocations.load() - before, 0);
#else
    (void)before;
#endif
#if !defined(EIGEN_RUNTIME_NO_MALLOC) && !defined(INSOLE_COUNT_ALLOCATIONS)
    std::printf("no heap check in this build (the sanitizer build runs the replay for memory errors; "
                "the heap checks run in the host build)\n");
#endif
    EXPECT_EQ(accepted, in.size());
    EXPECT_TRUE(out.pos.allFinite());
}

TEST(ReplayCore, UnaidedMechanizationFollowsAnExactWalk) {
    // Noise-free synthetic strides: the samples are the exact specific force and body rate, so
    // strapdown alone, started from the true state, must stay on the truth. Rotating f_k with
    // C_k instead of the interval's mean attitude fails this by ~8 cm after three strides.
    synth::WalkParams p;
    p.seconds = 6.0;
    p.gyro_noise_rad_s = 0.0;
    p.accel_noise_m_s2 = 0.0;
    const std::vector<synth::WalkSample> walk = synth::generate_walk(p);
    nav::NominalState<double> x;
    const nav::Vec3<double> g(0, 0, p.gravity_m_s2);
    for (std::size_t k = 1; k < walk.size(); ++k) {
        const auto s = cli::to_nav_sample<double>(walk[k].imu);
        nav::mechanize(x, s.accel, s.gyro, 1.0 / p.rate_hz, g);
    }
    const auto& truth = walk.back().truth;
    const nav::Vec3<double> tp(truth.pos_m[0], truth.pos_m[1], truth.pos_m[2]);
    EXPECT_LT((x.p - tp).norm(), 0.005) << "after " << synth::stride_count(p) << " strides";
    EXPECT_LT(x.v.norm(), 0.005);
}

TEST(ReplayCore, DefaultsServe100To1000Hz) {
    // The SHOE window is set in seconds and its statistic is a window mean, so one parameter
    // set must find the same stances and the same walk at any rate the product may see.
    for (const double rate : {100.0, 200.0, 400.0, 1000.0}) {
        synth::WalkParams p;
        p.rate_hz = rate;
        p.seconds = 40.0;
        const std::vector<synth::WalkSample> walk = synth::generate_walk(p);
        nav::Navigator<double> nav(nav::NavConfig{}, rate);
        nav::NavOutput<double> out;
        std::size_t stance = 0, true_stance = 0;
        for (const auto& s : walk) {
            ASSERT_TRUE(nav.process(cli::to_nav_sample<double>(s.imu), out));
            stance += out.stance ? 1u : 0u;
            true_stance += s.truth.stance ? 1u : 0u;
        }
        const double dist = synth::walk_distance_m(p);
        const auto& truth = walk.back().truth;
        const double err = std::hypot(out.pos.x() - truth.pos_m[0], out.pos.y() - truth.pos_m[1]);
        SCOPED_TRACE(rate);
        EXPECT_EQ(out.step_count, static_cast<std::uint32_t>(synth::stride_count(p)));
        EXPECT_NEAR(static_cast<double>(stance) / static_cast<double>(true_stance), 1.0, 0.1);
        EXPECT_LT(err, 0.01 * dist);
    }
}

// Step covariance on whole navigator replays of noisy synthetic walks, against the exact truth:
// every step's covariance positive definite, float close to double, and the NEES of the step
// errors (dx, dy, dz, dpsi) consistent when the filter's noise matches the walk's.
namespace {
struct StepNees {
    double mean = 0.0;
    int steps = 0;
    double min_eig = 1e300, float_rel = 0.0;
    double comp[4] = {0, 0, 0, 0}, comp_step[4] = {0, 0, 0, 0};
    double mean_step = 0.0;
};
StepNees step_nees(double noise_scale, int seeds) {
    StepNees r;
    double sum = 0.0, sum_step = 0.0;
    for (int seed = 1; seed <= seeds; ++seed) {
        synth::WalkParams p = walk_params();
        p.seconds = 40.0;
        p.seed = static_cast<std::uint64_t>(seed);
        const std::vector<synth::WalkSample> walk = synth::generate_walk(p);
        nav::NavConfig cfg;
        cfg.initial_yaw_rad = p.heading_rad;
        if (noise_scale > 0.0) {  // else the defaults (inflated for real recordings)
            cfg.noise.gyro_noise_rad_s = noise_scale * p.gyro_noise_rad_s;
            cfg.noise.accel_noise_m_s2 = noise_scale * p.accel_noise_m_s2;
        }
        nav::Navigator<double> nd(cfg, p.rate_hz);
        nav::Navigator<float> nf(cfg, p.rate_hz);
        nav::NavOutput<double> od;
        nav::NavOutput<float> of;
        bool have_prev = false;
        recording::TrajectoryRow prev{};
        for (const auto& s : walk) {
            nd.process(cli::to_nav_sample<double>(s.imu), od);
            nf.process(cli::to_nav_sample<float>(s.imu), of);
            if (!od.step_event) continue;
            if (have_prev) {  // the first step starts at the alignment, not at a truth sample we kept
                Eigen::Vector4d e;
                for (int i = 0; i < 3; ++i) e[i] = (s.truth.pos_m[i] - prev.pos_m[i]) - od.step.dp[i];
                e[3] = std::remainder((s.truth.euler_rad[2] - prev.euler_rad[2]) - od.step.dyaw, 2.0 * nav::kPi);
                // The same error in the step frame of the true start heading.
                const double ty = prev.euler_rad[2], cy = std::cos(ty), sy = std::sin(ty);
                const double tdx = s.truth.pos_m[0] - prev.pos_m[0], tdy = s.truth.pos_m[1] - prev.pos_m[1];
                Eigen::Vector4d ef = e;
                ef[0] = (cy * tdx + sy * tdy) - od.step.dp_step[0];
                ef[1] = (-sy * tdx + cy * tdy) - od.step.dp_step[1];
                const Eigen::Matrix4d cs = od.step.cov_step;
                r.min_eig = std::min(r.min_eig, Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(cs).eigenvalues().minCoeff());
                sum_step += ef.dot(cs.ldlt().solve(ef));
                for (int i = 0; i < 4; ++i) r.comp_step[i] += ef[i] * ef[i] / cs(i, i);
                const Eigen::Matrix4d c = od.step.cov;
                r.min_eig = std::min(r.min_eig, Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(c).eigenvalues().minCoeff());
                sum += e.dot(c.ldlt().solve(e));
                for (int i = 0; i < 4; ++i) r.comp[i] += e[i] * e[i] / c(i, i);
                ++r.steps;
                if (of.step_event) {
                    const Eigen::Vector4d sd = c.diagonal().cwiseSqrt();
                    r.float_rel = std::max(r.float_rel, ((of.step.cov.cast<double>() - c).cwiseAbs().array() /
                                                         (sd * sd.transpose()).array()).maxCoeff());
                }
            }
            prev = s.truth;
            have_prev = true;
        }
    }
    r.mean = sum / r.steps;
    r.mean_step = sum_step / r.steps;
    return r;
}
}  // namespace

TEST(ReplayCore, StepCovarianceIsConsistentWithTheTruth) {
    const StepNees matched = step_nees(1.0, 4);
    const StepNees defaults = step_nees(-1.0, 1);
    std::printf("step NEES against truth over %d steps (chi2(4) mean 4), filter noise = walk noise: NED %.2f, "
                "step frame %.2f (per component %.2f %.2f %.2f %.2f); default noise: %.2f / %.2f; min eigenvalue "
                "%.3g; float vs double %.3g of sigma_i sigma_j\n",
                matched.steps, matched.mean, matched.mean_step, matched.comp_step[0] / matched.steps,
                matched.comp_step[1] / matched.steps, matched.comp_step[2] / matched.steps,
                matched.comp_step[3] / matched.steps, defaults.mean, defaults.mean_step, matched.min_eig,
                matched.float_rel);
    RecordProperty("step_nees_step_frame", std::to_string(matched.mean_step));
    RecordProperty("step_nees_matched", std::to_string(matched.mean));
    EXPECT_GT(matched.steps, 100);
    EXPECT_GT(matched.min_eig, 0.0);
    EXPECT_LT(matched.float_rel, 0.05);
    // The filter is conservative here (the ZUPT's sigma covers real heel strikes, the walk's stances
    // are exactly still): the bound is "never overconfident by more than 2x in variance, never
    // more than 8x too cautious".
    EXPECT_GT(matched.mean_step, 4.0 / 8.0);
    EXPECT_LT(matched.mean_step, 4.0 * 2.0);
    EXPECT_LT(matched.mean, 4.0 * 2.0);
}
