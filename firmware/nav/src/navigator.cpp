#include "insole/nav/navigator.hpp"
#include "insole/nav/profile.hpp"

#include <algorithm>
#include <cmath>

namespace insole::nav {

namespace {
template <typename S> bool finite3(const Vec3<S>& v) {
    return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

// The strapdown step with every call inside it inlined. Its code on the Cortex-M4 otherwise
// depends on how much inlining the rest of this unit leaves GCC room for: splitting process() into
// named units put the 3x3 products of mechanize() out of line (+182 instructions per pipeline
// frame). The same operations in the same order either way; only the calls go.
template <typename S>
[[gnu::flatten]] Vec3<S> mechanize_inlined(NominalState<S>& x, const Vec3<S>& f_b, const Vec3<S>& w_b, S dt,
                                           const Vec3<S>& g_n) {
    return mechanize(x, f_b, w_b, dt, g_n);
}
}  // namespace

template <typename S, CovariancePredict Pol>
Navigator<S, Pol>::Navigator(const NavConfig& cfg, double nominal_rate_hz) : cfg_(cfg) {
    const double rate = nominal_rate_hz > 0.0 ? nominal_rate_hz : 400.0;
    g_n_ = Vec3<S>(S(0), S(0), S(cfg.gravity_m_s2));
    clock_.configure(rate, cfg.max_dt_s);
    shoe_.configure(cfg.shoe, rate, S(cfg.gravity_m_s2));
    align_.configure(cfg, rate);
    ekf_.init(cfg);
    zupt_.configure(cfg);
    zaru_.configure(cfg, rate, clock_.nominal_dt());
    steps_.configure(cfg, rate);
    if (cfg.false_stance_swing_s > 0.0 && cfg.false_stance_speed_m_s > 0.0) {
        const double n = std::ceil(std::min(cfg.false_stance_swing_s, 10.0) * rate);
        guard_swing_samples_ = n < 1.0 ? 1u : static_cast<std::uint32_t>(n);
        guard_speed2_ = S(cfg.false_stance_speed_m_s * cfg.false_stance_speed_m_s);
        guard_confirm_samples_ = static_cast<std::uint32_t>(std::ceil(std::min(cfg.false_stance_confirm_s, 10.0) * rate));
    }
    height_.configure(cfg, rate);
    const double stance_min = std::ceil(0.1 * rate);  // a stance shorter than 0.1 s is not a step's
    mag_.min_stance_samples = stance_min < 1.0 ? 1u : static_cast<std::uint32_t>(stance_min);
    mag_.qsf.configure(cfg.mag);
    const double tail = std::round(cfg.mag.stance_tail_s * rate);
    mag_.acc.configure(tail > 0.0 ? static_cast<std::uint32_t>(std::min(tail, 1e6)) : 0u);
    mag_.offset_var = S(cfg.mag.offset_sigma_rad * cfg.mag.offset_sigma_rad);
    // The gyro heading's drift in the offset filter: the EKF's own models (its start yaw and
    // gyro-bias std, its angular-rate white noise as a density, its bias random walk).
    mag_.off.init(mag_.offset_var, S(cfg.init_att_yaw_rad * cfg.init_att_yaw_rad),
                  S(cfg.init_gyro_bias_rad_s * cfg.init_gyro_bias_rad_s));
    mag_.off_qc = S(cfg.noise.gyro_noise_rad_s * cfg.noise.gyro_noise_rad_s / rate);
    mag_.off_qb = S(cfg.noise.gyro_bias_rw_rad_s2 * cfg.noise.gyro_bias_rw_rad_s2);
    mag_.aid = cfg.mag.method <= 3u ? static_cast<HeadingAid>(cfg.mag.method) : HeadingAid::None;
}

// One sample: its time base, the stance test, then the alignment until it is done and the
// navigation after it, and the health and pose it leaves.
template <typename S, CovariancePredict Pol> bool Navigator<S, Pol>::process(const ImuSample<S>& in, NavOutput<S>& out) {
    if (!finite3(in.accel) || !finite3(in.gyro)) {
        ++health_.nonfinite_inputs_dropped;
        return false;
    }
    SampleInterval<S> iv;
    if (!clock_.advance(in.t_us, health_, iv)) return false;
    profile::begin(profile::Stage::Detectors);
    const bool stance = guard_stance(shoe_.update(in.accel, in.gyro, iv.dt));
    profile::end(profile::Stage::Detectors);
    out.step_event = false;
    out.mag_event = false;
    out.qsf = false;
    if (mode_ == NavMode::Aligning) align(in, stance, iv);
    if (mode_ == NavMode::Navigating) navigate(in, stance, iv, out);
    prev_stance_ = stance;
    report_covariance_health();
    fill_output(in, out);
    out.stance = stance;
    return true;
}

// The false-stance guard (NavConfig::false_stance_swing_s): a stance that starts early in a swing
// while the INS says the foot moves fast is held back until it has lasted
// false_stance_confirm_s; one that ends sooner was mid-swing and stays swing. Navigating only:
// the alignment's still run has no swing before it.
template <typename S, CovariancePredict Pol> bool Navigator<S, Pol>::guard_stance(bool detected) {
    if (!detected) {
        if (guard_held_ > 0u) ++health_.false_stances_rejected;
        guard_held_ = 0u;
        return false;
    }
    if (guard_held_ > 0u) {
        if (guard_confirm_samples_ == 0u || ++guard_held_ <= guard_confirm_samples_) return false;
        guard_held_ = 0u;  // long enough: a real stance, late by the confirmation time
        return true;
    }
    if (!prev_stance_ && mode_ == NavMode::Navigating && steps_.swing_run() < guard_swing_samples_ &&
        x_.v.template head<2>().squaredNorm() > guard_speed2_) {
        guard_held_ = 1u;
        return false;
    }
    return true;
}

// Level on the initial still run. Navigation starts when the run is long enough, or at the first
// motion if at least one detector window of stillness preceded it, so the first step is never
// lost to the alignment.
template <typename S, CovariancePredict Pol>
void Navigator<S, Pol>::align(const ImuSample<S>& in, bool stance, const SampleInterval<S>& iv) {
    const bool timed_out = clock_.since_first_s(in.t_us) > cfg_.align_max_s;
    if (stance) {
        align_.add(in.accel, in.gyro, iv.dt);
    } else if (align_.samples() >= static_cast<std::uint32_t>(shoe_.window())) {
        start_navigation();
    } else {
        align_.restart();
    }
    if (mode_ == NavMode::Aligning && (align_.complete() || timed_out)) {
        if (align_.samples() == 0) align_.level_on(in.accel);
        start_navigation();
    }
}

// A start that was not still (AlignmentReport::not_still) differs from a still one in three ways:
// initial_yaw_rad is the heading at the run's first sample, so the heading the foot turned
// through during the run (the vertical part of its bias-corrected rotation) is added to it; the
// filter starts each flagged axis' bias from the alignment's posterior variance (at least
// init_gyro_bias_rad_s), so the angular-rate update can still learn what the shrinkage left out;
// and health().start_not_still says why. The rest of that first stance is no zero angular-rate
// update's: the foot was moving in it, and a turn slower than the update's gate would be learnt
// as bias (a 2 deg/s turn on the simulated office: -100 deg of heading); the update starts at the
// first stance after a swing. A still start is started exactly as before.
template <typename S, CovariancePredict Pol> void Navigator<S, Pol>::start_navigation() {
    x_ = NominalState<S>{};
    x_.bg = align_.gyro_bias();
    const AlignmentReport<S>& r = align_.report();
    S yaw = S(cfg_.initial_yaw_rad);
    if (r.not_still) yaw += (align_.attitude(yaw) * align_.rotation()).z();
    x_.C = align_.attitude(yaw);
    ekf_.init(cfg_);
    if (r.not_still) {
        const S floor = S(cfg_.init_gyro_bias_rad_s * cfg_.init_gyro_bias_rad_s);
        ekf_.set_gyro_bias_variance(r.gyro_bias_var.cwiseMax(floor));
    }
    ekf_.start_step(x_.C);
    steps_.start(x_.p, yaw);
    height_.start(x_.p.z());
    health_.start_not_still = r.not_still;
    start_stance_moving_ = r.not_still != 0;
    mode_ = NavMode::Navigating;
}

// One navigating sample: the stance that just ended (its magnetic heading aid, applied to the
// state as it was at the end of the stance, and its last zero-rate block), the strapdown and the
// covariance predict, this stance sample's updates, and the step it may close.
template <typename S, CovariancePredict Pol>
void Navigator<S, Pol>::navigate(const ImuSample<S>& in, bool stance, const SampleInterval<S>& iv, NavOutput<S>& out) {
    profile::begin(profile::Stage::Detectors);
    if (!stance && prev_stance_) finish_stance(out);
    profile::end(profile::Stage::Detectors);
    profile::begin(profile::Stage::Zupt);
    if (!stance) {
        zaru_.stance_end(ekf_, x_, health_);
        start_stance_moving_ = false;
    }
    profile::end(profile::Stage::Zupt);
    profile::begin(profile::Stage::Mechanize);
    const Vec3<S> a_n = mechanize_inlined(x_, in.accel, in.gyro, iv.dt, g_n_);
    profile::end(profile::Stage::Mechanize);
    profile::begin(profile::Stage::Predict);
    ekf_.predict(x_.C, a_n, iv.dt);
    if (iv.gap_s > S(0)) ekf_.predict(x_.C, a_n, iv.gap_s);
    profile::end(profile::Stage::Predict);
    profile::begin(profile::Stage::Zupt);
    // A stance sample only the stride floor admits (a foot still rolling): its ZUPT is weighed
    // against the power law's threshold (NavConfig::zupt_floor_sigma_gain), and it takes no ZARU
    // (a rolling foot's rate is no gyro bias) and no part in the stance's magnetic field.
    const bool floor_only = stance && shoe_.floor_only();
    if (stance) {
        // A still foot whose vertical specific force says it moves (a lift): no vertical ZUPT.
        const bool riding = height_.stance_sample(a_n.z() + g_n_.z(), !prev_stance_, ekf_, x_, health_);
        zupt_.apply(shoe_.statistic(), shoe_.newest_statistic(), shoe_.power_law_threshold(), floor_only, ekf_, x_,
                    health_, riding);
        if (!start_stance_moving_ && !floor_only) zaru_.stance_sample(in.gyro, ekf_, x_, health_);
    }
    profile::end(profile::Stage::Zupt);
    if (stance) {
        // The stance's field from the samples the power law admits: a rolling foot turns the
        // sensor through the field, and a stance of such samples alone is left out like a blip
        // in the swing.
        if (!prev_stance_) mag_.acc.reset();
        if (!floor_only) mag_.acc.add(in);
    }
    reorthonormalize_if_due();
    if (!stance && prev_stance_) height_.swing_started(x_.p.z());
    // The step about to close: its class and level constraint, before its event is taken.
    StepKind kind = StepKind::Unknown;
    S rise = S(0);
    if (steps_.closes(stance, prev_stance_)) {
        const Vec3<S> d = x_.p - steps_.last_stance_pos();
        rise = -d.z();
        kind = height_.on_step(d.z(), d.template head<2>().norm(), ekf_, x_, health_);
    }
    if (steps_.update(stance, prev_stance_, in.t_us, x_, ekf_, out.step)) {
        out.step.kind = kind;
        out.step.rise = rise;
        out.step.floor = height_.floor();
        out.step.floor_confidence = height_.floor_confidence();
        out.step_event = true;
    }
}

template <typename S, CovariancePredict Pol> void Navigator<S, Pol>::reorthonormalize_if_due() {
    if (++since_orthonormalize_ < cfg_.reorthonormalize_every) return;
    reorthonormalize(x_.C);
    since_orthonormalize_ = 0;
    ++health_.reorthonormalizations;
}

template <typename S, CovariancePredict Pol> void Navigator<S, Pol>::report_covariance_health() {
    const CovarianceCounters& c = ekf_.counters();
    health_.updates_rejected_negative_variance = c.rejected_negative_variance + c.rejected_singular;
    health_.variance_clamped_floor = c.clamped_floor;
    health_.variance_clamped_ceiling = c.clamped_ceiling;
    health_.covariance_forced_symmetry = c.forced_symmetry;
}

template <typename S, CovariancePredict Pol> void Navigator<S, Pol>::fill_output(const ImuSample<S>& in, NavOutput<S>& out) {
    out.t_us = in.t_us;
    out.mode = mode_;
    out.pos = x_.p;
    out.vel = x_.v;
    out.q = Quat<S>(x_.C);
    out.euler = euler_from_dcm(x_.C);
    out.p_diag = ekf_.P().diagonal();
    out.step_count = steps_.count();
    out.distance = steps_.distance();
    out.shoe_stat = shoe_.statistic();
    out.shoe_threshold = shoe_.threshold();
    height_.fill(out);
}

template class Navigator<float>;
template class Navigator<double>;
// The benchmark's dense-predict reference; images that do not use it drop it (--gc-sections).
template class Navigator<float, CovariancePredict::Dense>;
template class Navigator<double, CovariancePredict::Dense>;

}  // namespace insole::nav
