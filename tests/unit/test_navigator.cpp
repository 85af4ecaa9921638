#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "insole/nav/angles.hpp"
#include "insole/nav/navigator.hpp"

using namespace insole::nav;

TEST(Navigator, OneHourStationaryHasNoNanAndBoundedDrift) {
    const double rate = 200.0;
    NavConfig cfg;
    Navigator<double> nav(cfg, rate);
    std::mt19937 rng(7);
    std::normal_distribution<double> n01(0.0, 1.0);
    // A tilted foot at rest with realistic noise and constant biases.
    const Mat3<double> C = dcm_from_euler(0.05, -0.6, 0.0);  // GX5-like 35 deg static tilt
    const Vec3<double> f_true = C.transpose() * Vec3<double>(0, 0, -9.80665);
    const Vec3<double> ba(0.02, -0.03, 0.05), bg(0.002, -0.001, 0.003);
    NavOutput<double> out;
    double max_pos = 0.0, max_vel = 0.0;
    bool all_finite = true;
    const long n = static_cast<long>(3600.0 * rate);
    for (long k = 0; k < n; ++k) {
        ImuSample<double> s;
        s.t_us = static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e6 / rate));
        for (int i = 0; i < 3; ++i) {
            s.accel(i) = f_true(i) + ba(i) + 0.01 * n01(rng);
            s.gyro(i) = bg(i) + 0.002 * n01(rng);
        }
        ASSERT_TRUE(nav.process(s, out));
        all_finite = all_finite && out.pos.allFinite() && out.vel.allFinite() &&
                     out.euler.allFinite() && out.p_diag.allFinite();
        max_pos = std::max(max_pos, out.pos.norm());
        max_vel = std::max(max_vel, out.vel.norm());
    }
    EXPECT_TRUE(all_finite);
    EXPECT_EQ(out.mode, NavMode::Navigating);
    EXPECT_LT(max_pos, 0.05);   // metres after an hour
    EXPECT_LT(max_vel, 0.01);   // m/s
    EXPECT_NEAR(out.euler.y(), -0.6, 0.01);
    // Variances stay positive and yaw variance grows (heading is unobservable) but is capped.
    for (int i = 0; i < State::size; ++i) EXPECT_GT(out.p_diag(i), 0.0);
}

TEST(Navigator, DropsNonFiniteAndNonIncreasingSamplesWithoutTouchingTheState) {
    Navigator<float> nav(NavConfig{}, 400.0);
    NavOutput<float> out;
    ImuSample<float> s;
    s.accel = Vec3<float>(0, 0, -9.80665f);
    s.t_us = 1000;
    ASSERT_TRUE(nav.process(s, out));
    ImuSample<float> bad = s;
    bad.t_us = 3500;
    bad.gyro.x() = std::nanf("");
    EXPECT_FALSE(nav.process(bad, out));
    EXPECT_EQ(nav.health().nonfinite_inputs_dropped, 1u);
    ImuSample<float> back = s;  // same timestamp again
    EXPECT_FALSE(nav.process(back, out));
    EXPECT_EQ(nav.health().time_reversals, 1u);
    s.t_us = 3500;
    EXPECT_TRUE(nav.process(s, out));
}

namespace {
// A level foot for `seconds` at 200 Hz, its gyro reading bg + motion(t) + noise and its
// accelerometer level gravity + noise. Returns the navigator's yaw at the end.
template <typename S, typename Motion>
double level_foot(Navigator<S>& nav, double seconds, const Vec3<double>& bg, unsigned seed, Motion motion) {
    const double rate = 200.0;
    std::mt19937 rng(seed);
    std::normal_distribution<double> n01(0.0, 1.0);
    NavOutput<S> out;
    const long n = static_cast<long>(seconds * rate);
    for (long k = 0; k < n; ++k) {
        const double t = static_cast<double>(k) / rate;
        ImuSample<S> s;
        s.t_us = static_cast<std::int64_t>(std::llround(t * 1e6));
        const Vec3<double> w = motion(t);
        for (int i = 0; i < 3; ++i) {
            s.accel(i) = S((i == 2 ? -9.80665 : 0.0) + 0.005 * n01(rng));
            s.gyro(i) = S(bg(i) + w(i) + 0.001 * n01(rng));
        }
        EXPECT_TRUE(nav.process(s, out));
    }
    EXPECT_EQ(out.mode, NavMode::Navigating);
    return static_cast<double>(out.euler.z());
}

// A level foot standing for `still_s` after `fidget_s` of slow rotation (a person shifting
// their weight: the stance test passes it), with a constant gyro bias and noise. Returns the
// navigator's yaw at the end, which drifts at (true - estimated) z bias.
template <typename S>
double stand(Navigator<S>& nav, double fidget_amp_rad_s, double fidget_s, double still_s, const Vec3<double>& bg) {
    return level_foot(nav, fidget_s + still_s, bg, 11, [&](double t) {
        const double a = t < fidget_s ? fidget_amp_rad_s : 0.0;
        return Vec3<double>(0.6 * a * std::sin(2 * kPi * t / 1.2), 0.0, a * std::cos(2 * kPi * t / 1.6));
    });
}
}  // namespace

// The coarse alignment's gyro bias (NavConfig::gyro_bias_prior_rad_s): a still start keeps the
// mean gyro, a fidgeting one (gx5_hallway trial 33: 1-3 deg/s of rotation during its first
// "still" second) is shrunk towards 0 and flagged, and the heading drift that the mean's z part
// would cause (ZUPTs never correct it) goes down accordingly.
TEST(Navigator, AlignmentShrinksAFidgetingStartsGyroMeanAndFlagsIt) {
    const Vec3<double> bg(0.004, -0.003, 0.004);  // 0.2 deg/s: inside the prior
    NavConfig cfg;
    cfg.zaru_sigma_1s_rad_s = 0.0;  // the alignment alone: no ZARU to learn the bias later
    const double p = cfg.gyro_bias_prior_rad_s;
    ASSERT_GT(p, 0.0);

    Navigator<double> still(cfg, 200.0);
    const double yaw_still = stand(still, 0.0, 0.6, 60.0, bg);
    const AlignmentReport<double>& rs = still.alignment();
    EXPECT_GE(rs.samples, 100u);
    EXPECT_EQ(rs.blocks, rs.samples / 20u);
    EXPECT_FALSE(rs.not_still);
    for (int i = 0; i < 3; ++i) {
        EXPECT_LT(rs.gyro_mean_se(i), 0.05 * p);
        EXPECT_NEAR(rs.gyro_bias(i), bg(i), 2e-4);  // the mean, barely shrunk (< 0.3 %)
        EXPECT_NEAR(rs.gyro_bias(i), rs.gyro_mean(i), 3e-3 * std::fabs(rs.gyro_mean(i)));
    }
    EXPECT_LT(std::fabs(yaw_still), 60.0 * 2e-4);

    const double amp = 0.06;  // 3.4 deg/s
    Navigator<double> fidget(cfg, 200.0);
    const double yaw_fidget = stand(fidget, amp, 0.6, 60.0, bg);
    const AlignmentReport<double>& rf = fidget.alignment();
    EXPECT_TRUE(rf.not_still);
    EXPECT_GT(rf.gyro_mean_se.z(), p);
    const double kp = cfg.align_rate_sigmas * p;
    for (int i = 0; i < 3; ++i) {  // the MAP estimate, per axis (u2: a mean beyond K priors)
        const double se2 = rf.gyro_mean_se(i) * rf.gyro_mean_se(i), m = rf.gyro_mean(i);
        const double u2 = std::fabs(m) > kp ? m * m : 0.0;
        EXPECT_NEAR(rf.gyro_bias(i), m * p * p / (p * p + se2 + u2), 1e-12);
        EXPECT_NEAR(rf.gyro_bias_var(i), p * p * (se2 + u2) / (p * p + se2 + u2), 1e-15);
    }
    EXPECT_TRUE(rf.not_still & kAlignScatter);
    EXPECT_EQ(fidget.health().start_not_still, rf.not_still);
    EXPECT_EQ(still.health().start_not_still, 0u);
    const double err_mean = std::fabs(rf.gyro_mean.z() - bg.z()), err_bias = std::fabs(rf.gyro_bias.z() - bg.z());
    EXPECT_GT(err_mean, 0.015);            // the wander's mean over the run: what the old rule kept
    EXPECT_LT(err_bias, 0.4 * err_mean);
    // The yaw drift of the minute standing still follows the bias error.
    NavConfig off = cfg;
    off.gyro_bias_prior_rad_s = 0.0;  // the mean as it is
    Navigator<double> old_rule(off, 200.0);
    const double yaw_old = stand(old_rule, amp, 0.6, 60.0, bg);
    EXPECT_EQ(old_rule.alignment().gyro_bias, old_rule.alignment().gyro_mean);
    EXPECT_FALSE(old_rule.alignment().not_still);
    EXPECT_GT(std::fabs(yaw_old), 60.0 * 0.02);
    EXPECT_LT(std::fabs(yaw_fidget), 0.4 * std::fabs(yaw_old));

    // Single precision: the same decision and estimate.
    Navigator<float> f(cfg, 200.0);
    stand(f, amp, 0.6, 1.0, bg);
    EXPECT_TRUE(f.alignment().not_still);
    EXPECT_NEAR(f.alignment().gyro_bias.z(), rf.gyro_bias.z(), 1e-4);
}

namespace {
// A level foot turning on the spot about the vertical at `turn_rad_s` for `turn_s` (the stance
// test passes it: 3 deg/s is 30 sigma_w, far under SHOE's threshold), then standing for
// `still_s`, with a constant bias and noise. The accelerometer sees the same level gravity
// throughout (a turn about the vertical leaves it alone), so the block means agree and only the
// size of the mean rate tells the turn from a bias. Returns the yaw at the end; the truth is
// turn_rad_s * turn_s (initial_yaw_rad 0 at the first sample).
template <typename S>
double turn_then_stand(Navigator<S>& nav, double turn_rad_s, double turn_s, double still_s, const Vec3<double>& bg) {
    return level_foot(nav, turn_s + still_s, bg, 12,
                      [&](double t) { return Vec3<double>(0.0, 0.0, t < turn_s ? turn_rad_s : 0.0); });
}
}  // namespace

// A start while the foot turns steadily (issue: a sensor whose stillest 0.5 s turned at 3.8 deg/s
// learnt that as bias and lost 47 deg of heading): the alignment flags it (the mean rate is beyond
// align_rate_sigmas priors), takes a bias near 0 instead of the turn, adds the turn it watched to
// the start heading and starts the bias with the posterior's std, so that the angular-rate
// update can learn the real bias from the first stance after a swing. The old rule keeps the turn as bias; the angular-rate gate
// then leaves every still sample out (they read -turn against that bias) and the heading turns
// away at the turn's rate for good.
TEST(Navigator, ASteadilyTurningStartIsFlaggedAndItsTurnIsNotLearntAsBias) {
    const Vec3<double> bg(0.002, -0.001, 0.003);  // 0.06-0.17 deg/s: inside the prior
    const double r = 3.0 * kPi / 180.0, turn_s = 2.0, still_s = 60.0;
    NavConfig cfg;
    ASSERT_GT(cfg.align_rate_sigmas, 0.0);
    ASSERT_GT(cfg.zaru_sigma_1s_rad_s, 0.0);
    Navigator<double> nav(cfg, 200.0);
    const double yaw = turn_then_stand(nav, r, turn_s, still_s, bg);
    const AlignmentReport<double>& a = nav.alignment();
    EXPECT_EQ(a.not_still, kAlignRateBeyondPrior);  // the block means agree: no scatter
    EXPECT_EQ(nav.health().start_not_still, kAlignRateBeyondPrior);
    EXPECT_NEAR(a.gyro_mean.z(), bg.z() + r, 2e-4);
    EXPECT_LT(std::fabs(a.gyro_bias.z() - bg.z()), 0.3 * cfg.gyro_bias_prior_rad_s);  // not the 3 deg/s turn
    EXPECT_NEAR(a.span_s, cfg.align_s, 0.02);
    EXPECT_GT(a.gyro_bias_var.z(), 0.9 * cfg.gyro_bias_prior_rad_s * cfg.gyro_bias_prior_rad_s);
    EXPECT_NEAR(a.gyro_bias.x(), a.gyro_mean.x(), 1e-3 * std::fabs(a.gyro_mean.x()) + 1e-9);  // still axes kept
    // The heading at the end is the turn's, off by what the bias error integrates: the rest of the
    // start's stance is no angular-rate update's (the foot moved in it; with the update, the
    // slower turns would be learnt as bias), so standing on in it learns nothing.
    const double drift = std::fabs(a.gyro_bias.z() - bg.z()) * (turn_s + still_s - a.span_s);
    EXPECT_LT(std::fabs(yaw - r * turn_s), drift + 0.2 * kPi / 180.0) << "yaw " << yaw << " truth " << r * turn_s;
    EXPECT_LT(std::fabs(yaw - r * turn_s), 6.0 * kPi / 180.0);
    EXPECT_EQ(nav.health().zaru_updates, 0u);
    EXPECT_GT(nav.filter().P()(State::bg.idx + 2, State::bg.idx + 2), 0.9 * a.gyro_bias_var.z())
        << "the z bias variance is still about the posterior's, for the first stance after a swing";

    // The old rule (no rate test): the turn becomes the bias and the heading runs away.
    NavConfig old = cfg;
    old.align_rate_sigmas = 0.0;
    Navigator<double> o(old, 200.0);
    const double yaw_old = turn_then_stand(o, r, turn_s, still_s, bg);
    EXPECT_EQ(o.alignment().not_still, 0);
    EXPECT_NEAR(o.alignment().gyro_bias.z(), bg.z() + r, 2e-4);
    EXPECT_GT(std::fabs(wrap_pi(yaw_old - r * turn_s)), 30.0 * kPi / 180.0);

    // A still start of the same sensor is started exactly as before: bias = the mean, no flag.
    Navigator<double> still(cfg, 200.0);
    turn_then_stand(still, 0.0, turn_s, 5.0, bg);
    EXPECT_EQ(still.alignment().not_still, 0);
    EXPECT_NEAR(still.alignment().gyro_bias.z(), still.alignment().gyro_mean.z(), 1e-6);

    // Single precision: the same decision and heading.
    Navigator<float> f(cfg, 200.0);
    const double yaw_f = turn_then_stand(f, r, turn_s, still_s, bg);
    EXPECT_EQ(f.alignment().not_still, kAlignRateBeyondPrior);
    EXPECT_NEAR(yaw_f, yaw, 2e-3);
}

// The zero angular-rate update (NavConfig::zaru_sigma_1s_rad_s): standing still, the gyro reads its
// bias, so the z part that the alignment got wrong (a fidgeting start under the old rule, which
// keeps the run's mean) is learnt and the heading stops drifting; without it nothing corrects
// that part (the yaw itself wraps over three minutes of the error). The filter starts sure of its bias (init_gyro_bias_rad_s, 0.03 deg/s), so the
// learning takes minutes of standing, as the measurement's std says it should.
TEST(Navigator, ZaruLearnsTheZBiasTheAlignmentGotWrong) {
    const Vec3<double> bg(0.004, -0.003, 0.004);
    NavConfig on;
    ASSERT_GT(on.zaru_sigma_1s_rad_s, 0.0);  // on by default
    on.gyro_bias_prior_rad_s = 0.0;  // keep the fidget's mean: a z-bias error of > 0.015 rad/s
    NavConfig off = on;
    off.zaru_sigma_1s_rad_s = 0.0;
    const double amp = 0.06, still_s = 180.0;
    Navigator<double> a(off, 200.0), b(on, 200.0);
    stand(a, amp, 0.6, still_s, bg);
    stand(b, amp, 0.6, still_s, bg);
    const double err_off = std::fabs(a.state().bg.z() - bg.z());
    const double err_on = std::fabs(b.state().bg.z() - bg.z());
    EXPECT_GT(err_off, 0.015);
    EXPECT_LT(err_on, 0.25 * err_off);  // the z-bias error is the heading's drift rate
    EXPECT_EQ(a.health().zaru_updates, 0u);
    EXPECT_GT(b.health().zaru_updates, static_cast<std::uint32_t>(0.9 * still_s / on.zaru_block_s));
    // float: the same estimate
    Navigator<float> f(on, 200.0);
    stand(f, amp, 0.6, still_s, bg);
    EXPECT_NEAR(static_cast<double>(f.state().bg.z()), b.state().bg.z(), 2e-4);
}

// A stance sample whose bias-corrected rate exceeds zaru_gate_rad_s is not used: a foot pivoting
// at 4 deg/s about the vertical still passes the stance test, and a ZARU on it would read the
// pivot as bias.
TEST(Navigator, ZaruLeavesAPivotingStanceAlone) {
    const double rate = 200.0, pivot = 4.0 * kPi / 180.0;
    auto run = [&](double gate, std::uint32_t& gated) {
        NavConfig cfg;
        cfg.zaru_gate_rad_s = gate;
        Navigator<double> nav(cfg, rate);
        std::mt19937 rng(3);
        std::normal_distribution<double> n01(0.0, 1.0);
        NavOutput<double> out;
        long stance = 0, n = static_cast<long>(61.0 * rate);
        for (long k = 0; k < n; ++k) {
            const double t = static_cast<double>(k) / rate;
            ImuSample<double> s;
            s.t_us = static_cast<std::int64_t>(std::llround(t * 1e6));
            s.accel = Vec3<double>(0.005 * n01(rng), 0.005 * n01(rng), -9.80665 + 0.005 * n01(rng));
            s.gyro = Vec3<double>(0.001 * n01(rng), 0.001 * n01(rng), (t < 1.0 ? 0.0 : pivot) + 0.001 * n01(rng));
            EXPECT_TRUE(nav.process(s, out));
            if (t >= 1.0 && out.stance) ++stance;
        }
        EXPECT_GT(stance, static_cast<long>(59.0 * rate));  // the pivot is "stance" to SHOE
        gated = nav.health().zaru_gated;
        return nav.state().bg.z();
    };
    std::uint32_t gated = 0, ungated = 0;
    EXPECT_LT(std::fabs(run(NavConfig{}.zaru_gate_rad_s, gated)), 1e-3);  // gated: the bias stays ~0
    EXPECT_GT(gated, static_cast<std::uint32_t>(59.0 * rate));
    EXPECT_GT(run(1.0, ungated), 0.4 * pivot);  // no gate: the pivot became bias
    EXPECT_EQ(ungated, 0u);
}

// The false-stance guard (NavConfig::false_stance_swing_s): a foot pushed forward to 2.5 m/s,
// pausing with no force and no rotation (the stance test passes), then braked to a stop. A short
// pause early in the swing is the running foot's back-swing: refused, so the foot keeps its speed
// through it and ends where it went. A long one is a stance, held back only by the confirmation.
namespace {
struct GuardRun {
    std::uint32_t refused = 0;
    long pause_stance = 0;  // pause samples the navigator called stance
    double x_end = 0.0, x_true = 0.0;
};
GuardRun push_pause_brake(const NavConfig& cfg, double pause_s) {
    const double rate = 400.0, g = 9.80665, a = 10.0, t_push = 0.25;
    Navigator<double> nav(cfg, rate);
    NavOutput<double> out;
    GuardRun r;
    const double t0 = 2.0, t1 = t0 + t_push, t2 = t1 + pause_s, t3 = t2 + t_push, t_end = t3 + 1.0;
    const long n = static_cast<long>(t_end * rate);
    for (long k = 0; k < n; ++k) {
        const double t = static_cast<double>(k) / rate;
        const double ax = (t >= t0 && t < t1) ? a : (t >= t2 && t < t3) ? -a : 0.0;
        ImuSample<double> s;
        s.t_us = static_cast<std::int64_t>(std::llround(t * 1e6));
        s.accel = Vec3<double>(ax, 0.0, -g);
        s.gyro = Vec3<double>::Zero();
        EXPECT_TRUE(nav.process(s, out));
        if (t >= t1 + 0.01 && t < t2) r.pause_stance += out.stance ? 1 : 0;
    }
    r.refused = nav.health().false_stances_rejected;
    r.x_end = nav.state().p.x();
    r.x_true = a * t_push * t_push + a * t_push * pause_s;  // two ramps and the pause at full speed
    return r;
}
}  // namespace

TEST(Navigator, FalseStanceGuardRefusesAShortPauseAtSpeedAndKeepsALongOne) {
    NavConfig on;
    ASSERT_GT(on.false_stance_swing_s, 0.0);  // on by default
    NavConfig off = on;
    off.false_stance_swing_s = 0.0;
    // 50 ms pause at 2.5 m/s, 0.25 s after the last stance: the stance test passes for its last
    // few samples (the 35 ms window), and without the guard those ZUPTs stop the foot (it then
    // ends about where the pause began: 0.01 m against 0.75 m).
    const GuardRun a = push_pause_brake(off, 0.05), b = push_pause_brake(on, 0.05);
    EXPECT_GT(a.pause_stance, 0);  // the stance test passes in the pause
    EXPECT_EQ(a.refused, 0u);
    EXPECT_GT(std::fabs(a.x_end - a.x_true), 0.3);
    EXPECT_EQ(b.pause_stance, 0);
    EXPECT_EQ(b.refused, 1u);
    EXPECT_LT(std::fabs(b.x_end - b.x_true), 0.02);
    // 0.3 s pause: a stance, used from its 0.05 s on; nothing refused.
    const GuardRun c = push_pause_brake(on, 0.3);
    EXPECT_EQ(c.refused, 0u);
    EXPECT_GT(c.pause_stance, static_cast<long>(0.18 * 400.0));
    EXPECT_LT(c.pause_stance, static_cast<long>(0.26 * 400.0));
}
