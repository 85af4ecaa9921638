// Plain input/output structs of the navigation core. No I/O, no heap.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "insole/nav/state_layout.hpp"

namespace insole::nav {

template <typename S> using Vec3 = Eigen::Matrix<S, 3, 1>;
inline constexpr int kMagArrayMax = 8;  // magnetometers an ImuSample can carry deviations of
template <typename S> using Mat3 = Eigen::Matrix<S, 3, 3>;
template <typename S> using Quat = Eigen::Quaternion<S>;

// One already-fused IMU sample in the body frame (x toe, y right, z down), SI units.
// The 8-IMU array fusion produces exactly this; a single-IMU recording is imported into it.
template <typename S> struct ImuSample {
    std::int64_t t_us = 0;      // sample time, microseconds since the start of the recording
    Vec3<S> accel = Vec3<S>::Zero();  // specific force, m/s^2 (about [0,0,-g] flat at rest)
    Vec3<S> gyro = Vec3<S>::Zero();   // angular rate, rad/s
    Vec3<S> mag = Vec3<S>::Zero();    // magnetic field, uT (valid only when mag_valid)
    bool mag_valid = false;           // a fresh magnetometer sample arrived with this frame
    // Array fusion: deviation of each magnetometer averaged into `mag` from that mean (uT, body
    // frame, minus its learned offset to the array mean), bit i of `mag_mask` = IMU i used. The
    // stance mean of these deviations gives the spread of the stance-mean fields across the ~2.4 cm
    // array, a direct measure of the local field gradient (StanceMagAccumulator::spread()).
    std::uint8_t mag_mask = 0;
    Vec3<S> mag_dev[kMagArrayMax] = {};
    std::uint8_t imu_excluded = 0;    // array fusion: bit i = IMU i excluded (ArrayFusion::health() says why)
};

// How a step (stance onset to stance onset) changed the height (insole/nav/height_aid.hpp).
enum class StepKind : std::uint8_t { Unknown = 0, Level = 1, StairUp = 2, StairDown = 3, RampUp = 4, RampDown = 5 };

// A step event: step-wise dead reckoning between two consecutive stance phases
// (OpenShoe-style), the input that two-foot or map-matching fusion wants.
template <typename S> struct StepEvent {
    std::uint32_t index = 0;     // 1-based step number
    std::int64_t t_us = 0;       // time of the stance onset that closed the step
    Vec3<S> dp = Vec3<S>::Zero();  // displacement since the previous stance, NED metres
    S dyaw = S(0);               // heading change since the previous stance, rad
    S yaw0 = S(0);               // heading at the step start (the previous stance onset), rad
    // dp in the step-start heading frame (OpenShoe's step frame): x along yaw0, y to its right,
    // z down. dp = Rz(yaw0) dp_step.
    Vec3<S> dp_step = Vec3<S>::Zero();
    // Covariances of the errors of (dp, dyaw) and of (dp_step, dyaw), order StepState (m^2,
    // m rad, rad^2): the step's own uncertainty, not the growth of the absolute variances. `cov`
    // includes the heading error at the step start (common to consecutive steps); `cov_step`
    // does not.
    Eigen::Matrix<S, StepState::size, StepState::size> cov =
        Eigen::Matrix<S, StepState::size, StepState::size>::Zero();
    Eigen::Matrix<S, StepState::size, StepState::size> cov_step =
        Eigen::Matrix<S, StepState::size, StepState::size>::Zero();
    StepKind kind = StepKind::Unknown;  // the height aid's class of this step (before its update)
    S rise = S(0);                      // height change before the level constraint, m (+ = up)
    std::int16_t floor = 0;             // the floor estimate after this step (NavOutput::floor)
    S floor_confidence = S(0);
};

// Counters of everything the filter refused, clamped or repaired.
struct HealthCounters {
    std::uint32_t zupt_updates = 0;
    std::uint32_t zaru_updates = 0;      // zero angular-rate updates applied (one per block)
    std::uint32_t zaru_gated = 0;        // stance samples rotating faster than the ZARU gate
    std::uint32_t false_stances_rejected = 0;  // detected stances judged mid-swing (NavConfig::false_stance_swing_s)
    std::uint32_t updates_rejected_negative_variance = 0;
    std::uint32_t variance_clamped_floor = 0;
    std::uint32_t variance_clamped_ceiling = 0;
    std::uint32_t nonfinite_inputs_dropped = 0;
    std::uint32_t time_gaps = 0;         // dt above the configured maximum (state coasts)
    std::uint32_t time_reversals = 0;    // non-increasing timestamps dropped
    std::uint32_t reorthonormalizations = 0;
    std::uint32_t covariance_forced_symmetry = 0;  // CovarianceCounters::forced_symmetry
    // Magnetic heading aid (per stance phase).
    std::uint32_t mag_stances = 0;              // stances with valid magnetic features
    std::uint32_t mag_stances_missing = 0;      // stances of a real step without fresh mag samples
    std::uint32_t mag_rejected_magnitude = 0;   // stance mean |m| implausible (saturated, dead)
    std::uint32_t heading_detections = 0;       // the selected detector passed
    std::uint32_t heading_updates = 0;          // heading measurements applied
    std::uint32_t heading_rejected_gate = 0;    // innovation failed the chi-square gate
    std::uint32_t heading_suspended = 0;        // fixes not applied: the aid suspended (consistency)
    std::uint32_t heading_suspensions = 0;      // times the consistency test suspended the aid
    std::uint32_t heading_initialised = 0;      // 1 once the start heading was set from the magnetometer
    std::uint32_t start_not_still = 0;          // AlignmentReport::not_still of the start (kAlign* bits)
    // Height aid (NavConfig::height).
    std::uint32_t height_updates = 0;           // level-step height constraints applied
    std::uint32_t height_level_steps = 0;
    std::uint32_t height_stair_steps = 0;
    std::uint32_t height_ramp_steps = 0;
    std::uint32_t lift_rides = 0;               // vertical motion detected while the foot was still
    std::uint32_t lift_samples = 0;             // stance samples with the vertical ZUPT off
};

// AlignmentReport::not_still bits: why the start was not still.
inline constexpr std::uint8_t kAlignScatter = 0x01;          // the block means scatter by more than the prior (a fidget)
inline constexpr std::uint8_t kAlignRateBeyondPrior = 0x02;  // |mean rate| > align_rate_sigmas priors (a steady turn)

// What the coarse alignment started the filter from (NavConfig::gyro_bias_prior_rad_s).
template <typename S> struct AlignmentReport {
    std::uint32_t samples = 0;                // still samples levelled on (0: not aligned yet)
    std::uint32_t blocks = 0;                 // complete align_block_s blocks among them
    S span_s = S(0);                          // time from the run's first sample to its last
    Vec3<S> gyro_mean = Vec3<S>::Zero();      // rad/s, mean gyro over the samples
    Vec3<S> gyro_mean_se = Vec3<S>::Zero();   // its standard error from the block means (0: < 2 blocks)
    Vec3<S> gyro_bias = Vec3<S>::Zero();      // the gyro bias the filter started from
    Vec3<S> gyro_bias_var = Vec3<S>::Zero();  // (rad/s)^2, its posterior variance (0: prior off)
    // kAlign* bits, 0 when still. Set, the bias was shrunk by more than half on some axis, the
    // filter starts from the posterior variance instead of init_gyro_bias_rad_s there, and the
    // heading may drift by up to about |gyro_mean - gyro_bias| until the angular-rate update
    // has learnt it.
    std::uint8_t not_still = 0;

    template <typename T> AlignmentReport<T> cast() const {
        AlignmentReport<T> r;
        r.samples = samples;
        r.blocks = blocks;
        r.span_s = static_cast<T>(span_s);
        r.gyro_mean = gyro_mean.template cast<T>();
        r.gyro_mean_se = gyro_mean_se.template cast<T>();
        r.gyro_bias = gyro_bias.template cast<T>();
        r.gyro_bias_var = gyro_bias_var.template cast<T>();
        r.not_still = not_still;
        return r;
    }
};

enum class NavMode : std::uint8_t {
    Aligning = 0,   // waiting for the first stationary interval
    Navigating = 1,
};

template <typename S> struct NavOutput {
    std::int64_t t_us = 0;
    NavMode mode = NavMode::Aligning;
    Vec3<S> pos = Vec3<S>::Zero();   // NED, metres, origin at the start point
    Vec3<S> vel = Vec3<S>::Zero();   // NED, m/s
    Quat<S> q = Quat<S>::Identity(); // body -> nav
    Vec3<S> euler = Vec3<S>::Zero(); // roll, pitch, yaw (ZYX), rad
    Eigen::Matrix<S, 15, 1> p_diag = Eigen::Matrix<S, 15, 1>::Zero();  // error-state variances
    bool stance = false;
    bool qsf = false;                // heading aid applied at this stance (magnetic issue)
    bool step_event = false;         // `step` holds a new step
    StepEvent<S> step{};
    std::uint32_t step_count = 0;
    S distance = S(0);               // horizontal distance walked, metres
    S shoe_stat = S(0);              // SHOE test statistic of the current window
    S shoe_threshold = S(0);         // the (adaptive) threshold it was compared with
    // Set on the first sample after a stance phase, when its magnetic features are complete.
    bool mag_event = false;
    Vec3<S> mag_mean_body = Vec3<S>::Zero();  // stance-mean raw field, body, uT
    Vec3<S> mag_levelled = Vec3<S>::Zero();   // calibrated levelled field, uT
    S mag_heading = S(0), mag_inclination = S(0), mag_magnitude = S(0), ins_heading = S(0), gyro_heading = S(0);
    S mag_glrt = S(0);                        // proposed statistic (0 while the window fills)
    S mag_spread = S(0);                      // stance RMS spread of the array's magnetometers, uT
    bool mag_spread_valid = false;            // every fresh sample of the stance had >= 3 of them
    bool mag_valid = false;                   // features valid (enough samples, plausible |m|)
    bool det_qsf = false, det_iqsf = false, det_proposed = false;  // each detector's decision
    S heading_innovation = S(0);              // z = wrap(psi_mag - psi_ins) when tested
    S heading_nis = S(0);                     // its consistency statistic q (MagConfig::consistency_window)
    bool heading_suspended = false;           // the aid suspended at this fix (consistency)
    // Vertical channel (insole/nav/height_aid.hpp).
    std::int16_t floor = 0;                   // floor index (the site's, or 0 = the start level)
    S floor_confidence = S(0);                // probability that `floor` is right, 0..1
    bool vertical_motion = false;             // the foot is still but moving vertically (a lift)
    // The running totals (stairs, climb, lift rides) are Navigator::height_summary(), not copied
    // into every output: the board pays for each field per frame.
};

}  // namespace insole::nav
