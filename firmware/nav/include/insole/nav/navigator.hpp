// The one entry point of the navigation core: fused IMU samples in, pose and events out.
#pragma once

#include "insole/nav/config.hpp"
#include "insole/nav/ekf.hpp"
#include "insole/nav/mag_features.hpp"
#include "insole/nav/qsf_detector.hpp"
#include "insole/nav/shoe.hpp"
#include "insole/nav/strapdown.hpp"
#include "insole/nav/types.hpp"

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
    const AlignmentReport<S>& alignment() const { return align_report_; }
    // Magnetometer calibration applied to every stance's mean field (identity by default).
    void set_mag_calibration(const MagCalibration<S>& c) { mag_cal_ = c; }
    const MagCalibration<S>& mag_calibration() const { return mag_cal_; }

private:
    void align_step(const ImuSample<S>& in, NavOutput<S>& out);
    void start_navigation();
    // The alignment's gyro bias (NavConfig::gyro_bias_prior_rad_s); fills align_report_.
    Vec3<S> gyro_bias_estimate();
    void fill_output(const ImuSample<S>& in, NavOutput<S>& out);
    void finish_stance(NavOutput<S>& out);
    void apply_zaru();
    // Once per run at most (MagConfig::initial_heading_from_mag); in src/navigator_heading.cpp.
    void set_heading_from_mag(S mag_heading, S ins_yaw, S var_yaw, NavOutput<S>& out);

    NavConfig cfg_;
    ShoeDetector<S> shoe_;
    ErrorStateEkf<S, Policy> ekf_;
    NominalState<S> x_;
    HealthCounters health_{};
    Vec3<S> g_n_ = Vec3<S>::Zero();
    S nominal_dt_ = S(0);
    // The last interval between samples and what process() made of it: the same interval (the
    // nominal one, nearly always) skips the double arithmetic, a library call per sample on the
    // Cortex-M4F. Same values as computing it again.
    std::int64_t dt_cache_us_ = -1;
    S dt_cache_ = S(0);
    bool dt_cache_gap_ = false;
    S zupt_sigma_ = S(0), zupt_sigma_gain_ = S(0);  // cfg_ in S
    // Zero angular-rate update: the passing stance samples of the block so far (apply_zaru).
    S zaru_sigma_1s_ = S(0), zaru_gate_sq_ = S(0);
    Vec3<S> zaru_sum_ = Vec3<S>::Zero();
    std::uint32_t zaru_n_ = 0, zaru_block_n_ = 0;  // block_n 0: off
    NavMode mode_ = NavMode::Aligning;
    bool have_prev_ = false;
    std::int64_t prev_t_us_ = 0;
    std::int64_t first_t_us_ = 0;
    // Alignment accumulators over the current still run.
    Vec3<S> align_f_sum_ = Vec3<S>::Zero();
    Vec3<S> align_w_sum_ = Vec3<S>::Zero();
    std::uint32_t align_n_ = 0;
    std::uint32_t align_need_ = 1;
    // The run's align_block_s blocks: the current one's gyro sum, and the sums of the complete
    // blocks' means and squared means (per axis), for the mean's standard error.
    Vec3<S> align_blk_sum_ = Vec3<S>::Zero();
    Vec3<S> align_bm_sum_ = Vec3<S>::Zero();
    Vec3<S> align_bm_sq_ = Vec3<S>::Zero();
    std::uint32_t align_blk_n_ = 0;
    std::uint32_t align_blk_need_ = 1;
    std::uint32_t align_blocks_ = 0;
    AlignmentReport<S> align_report_{};
    // Step bookkeeping.
    bool prev_stance_ = false;
    std::uint32_t swing_run_ = 0;
    std::uint32_t min_swing_samples_ = 1;
    Vec3<S> last_stance_pos_ = Vec3<S>::Zero();
    S last_stance_yaw_ = S(0);
    std::uint32_t step_count_ = 0;
    S distance_ = S(0);
    std::uint32_t since_orthonormalize_ = 0;
    // Magnetic heading aid (per stance phase).
    StanceMagAccumulator<S> mag_acc_;
    MagCalibration<S> mag_cal_{};
    QsfDetector<S> qsf_;
    HeadingAid aid_ = HeadingAid::None;
    std::uint32_t min_stance_samples_ = 1;
    bool have_gyro_heading_ = false;
    S gyro_heading_ = S(0);       // heading integrated from the INS without magnetic corrections
    S yaw_after_stance_ = S(0);   // INS yaw after the previous stance's heading update
};

extern template class Navigator<float>;
extern template class Navigator<double>;
extern template class Navigator<float, CovariancePredict::Dense>;
extern template class Navigator<double, CovariancePredict::Dense>;

}  // namespace insole::nav
