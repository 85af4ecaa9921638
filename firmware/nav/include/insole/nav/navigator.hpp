// The one entry point of the navigation core: fused IMU samples in, pose and events out.
#pragma once

#include "insole/nav/alignment.hpp"
#include "insole/nav/config.hpp"
#include "insole/nav/ekf.hpp"
#include "insole/nav/height_aid.hpp"
#include "insole/nav/mag_features.hpp"
#include "insole/nav/qsf_detector.hpp"
#include "insole/nav/shoe.hpp"
#include "insole/nav/step_events.hpp"
#include "insole/nav/strapdown.hpp"
#include "insole/nav/time_base.hpp"
#include "insole/nav/types.hpp"
#include "insole/nav/zero_rate_update.hpp"
#include "insole/nav/zero_velocity_update.hpp"

namespace insole::nav {

// `Policy` is CovariancePredict::Dense only in the benchmark's reference build (insole bench).
template <typename S, CovariancePredict Policy = CovariancePredict::Structured> class Navigator {
public:
    // `nominal_rate_hz` sizes the detector window; the actual dt comes from the timestamps.
    Navigator(const NavConfig& cfg, double nominal_rate_hz);

    // Feed one sample. Returns true and fills `out` when the sample was accepted; returns false
    // (and counts why in health()) when it was dropped: non-finite values or a timestamp that
    // does not increase. The state is never touched by a dropped sample.
    bool process(const ImuSample<S>& in, NavOutput<S>& out);

    const HealthCounters& health() const { return health_; }
    const NominalState<S>& state() const { return x_; }
    const ErrorStateEkf<S, Policy>& filter() const { return ekf_; }
    const NavConfig& config() const { return cfg_; }
    const AlignmentReport<S>& alignment() const { return align_.report(); }
    // Magnetometer calibration applied to every stance's mean field (identity by default).
    void set_mag_calibration(const MagCalibration<S>& c) { mag_.cal = c; }
    const MagCalibration<S>& mag_calibration() const { return mag_.cal; }
    // The height aid's running totals (stairs, climb, lift rides), read at the end of a run.
    HeightSummary<S> height_summary() const { return height_.summary(); }

    // The after-the-fact smoother's tap on the filter (ErrorStateEkf::set_observer); null: none.
    void set_filter_observer(EkfObserver<S>* o) { ekf_.set_observer(o); }

    // A check-in: the foot is at the known point p_ned (NED m, the navigation frame) with per-axis
    // std sigma_m, now (between two samples). A position measurement update (ErrorStateEkf::
    // position_fix, H = [0 I 0 0 0]), gated when gate_chi2 > 0; the correction is injected into the
    // state and the step bookkeeping is left as it is (the next step's displacement includes the
    // jump). False while aligning (no navigation frame yet) or when the update was refused; `status`
    // says which (RejectedGate: the innovation failed the gate).
    bool position_fix(const Vec3<S>& p_ned, const Vec3<S>& sigma_m, S gate_chi2, UpdateStatus& status) {
        status = UpdateStatus::RejectedSingular;
        if (mode_ != NavMode::Navigating) return false;
        VecN<S> dx;
        status = ekf_.position_fix(p_ned, x_.p, sigma_m, gate_chi2, dx);
        if (status != UpdateStatus::Applied) return false;
        ErrorStateEkf<S, Policy>::inject(x_, dx);
        return true;
    }

    // The estimated heading offset delta (MagConfig::offset_sigma_rad) and its variance, rad, rad^2.
    // When the start heading came from the magnetometer the frame is magnetic (plus D): delta is
    // then 0 by definition and its variance 0.
    S heading_offset() const { return mag_.offset; }
    S heading_offset_var() const { return mag_.offset_var; }

private:
    // The units process() calls, in its order.
    void align(const ImuSample<S>& in, bool stance, const SampleInterval<S>& iv);
    void start_navigation();
    void navigate(const ImuSample<S>& in, bool stance, const SampleInterval<S>& iv, NavOutput<S>& out);
    bool guard_stance(bool detected);  // the detector's stance, less those judged mid-swing
    void reorthonormalize_if_due();
    void report_covariance_health();
    void fill_output(const ImuSample<S>& in, NavOutput<S>& out);
    // The magnetic heading aid of a stance that just ended, in src/navigator_heading.cpp.
    void finish_stance(NavOutput<S>& out);
    void stance_headings(S ins_yaw, NavOutput<S>& out);
    bool stance_mag_features(const Vec3<S>& ins_euler, NavOutput<S>& out, MagStanceFeatures<S>& f);
    void heading_update(S mag_heading, S ins_yaw, NavOutput<S>& out);
    bool heading_suspended(S mag_heading, NavOutput<S>& out);  // the consistency fall-back
    void update_offset(S mag_heading, S r);                     // the offset's estimator takes a fix
    // Once per run at most (MagConfig::initial_heading_from_mag); in src/navigator_heading.cpp.
    void set_heading_from_mag(S mag_heading, S ins_yaw, S var_yaw, NavOutput<S>& out);

    // The magnetic heading aid's state (per stance phase).
    struct HeadingAidState {
        StanceMagAccumulator<S> acc;
        MagCalibration<S> cal{};
        QsfDetector<S> qsf;
        HeadingAid aid = HeadingAid::None;
        std::uint32_t min_stance_samples = 1;  // a shorter stance is a blip in the swing, not a step's
        bool have_gyro_heading = false;
        S gyro_heading = S(0);      // heading integrated from the INS without magnetic corrections
        S yaw_after_stance = S(0);  // INS yaw after the previous stance's heading update
        S offset = S(0);            // delta: psi_mag + D = psi + delta (heading_offset())
        S offset_var = S(0);        // its variance, from MagConfig::offset_sigma_rad (then off's)
        // The consistency fall-back (MagConfig::consistency_window): the running mean c of
        // wrap(psi_mag - gyro_heading) over the tested fixes (n of them, capped at
        // kConsistencyMemory), the last fixes' q in a ring, and whether the aid is suspended.
        S mag_gyro_mean = S(0);
        std::uint32_t mag_gyro_n = 0;
        S nis[kMaxConsistencyWindow] = {};
        std::uint32_t nis_next = 0, nis_count = 0;
        bool suspended = false;
        bool warming = false;  // this fix is one of the first K, tested only
        // The offset's estimator (HeadingOffsetFilter), the time of the last fix it took (s since
        // the first sample) and its drift's process noise per second; offset / offset_var above
        // are its estimate, which the EKF's update uses.
        HeadingOffsetFilter<S> off;
        S off_t = S(0), off_qc = S(0), off_qb = S(0);
    };

    NavConfig cfg_;
    Vec3<S> g_n_ = Vec3<S>::Zero();
    NavMode mode_ = NavMode::Aligning;
    TimeBase<S> clock_;
    ShoeDetector<S> shoe_;
    bool prev_stance_ = false;  // the previous accepted sample's stance decision
    // The false-stance guard (NavConfig::false_stance_swing_s): its swing and confirmation in
    // samples (swing 0: off) and the squared speed.
    std::uint32_t guard_swing_samples_ = 0, guard_confirm_samples_ = 0;
    S guard_speed2_ = S(0);
    std::uint32_t guard_held_ = 0;  // samples of the current early stance held back (0: none)
    bool start_stance_moving_ = false;  // in the first stance of a start that was not still: no ZARU
    CoarseAlignment<S> align_;
    NominalState<S> x_;
    ErrorStateEkf<S, Policy> ekf_;
    ZeroVelocityUpdate<S> zupt_;
    ZeroRateUpdate<S> zaru_;
    std::uint32_t since_orthonormalize_ = 0;
    StepTracker<S> steps_;
    HeightAid<S> height_;
    HeadingAidState mag_;
    HealthCounters health_{};
};

extern template class Navigator<float>;
extern template class Navigator<double>;
extern template class Navigator<float, CovariancePredict::Dense>;
extern template class Navigator<double, CovariancePredict::Dense>;

}  // namespace insole::nav
