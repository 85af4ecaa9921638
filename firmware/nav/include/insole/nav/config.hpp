// Every tunable of the navigation core, with its unit. Defaults are the one parameter set used
// for all real recordings; only the sensor noise block is overridden per dataset descriptor.
#pragma once

#include <cstdint>

#include "insole/nav/angles.hpp"
namespace insole::nav {

struct SensorNoise {
    // White-noise densities and bias random walks of the fused IMU sample.
    // Per-sample std at the sample rate. These are process-noise figures for the filter, not
    // datasheet densities: they also cover vibration and timing error at heel strike, and were
    // chosen on pyshoe_vicon (docs/algorithms.md#shoe).
    double gyro_noise_rad_s = 0.025;       // angular rate, rad/s
    double accel_noise_m_s2 = 0.5;         // specific force, m/s^2
    double gyro_bias_rw_rad_s2 = 1.0e-5;   // gyro bias random walk, rad/s per sqrt(s)
    double accel_bias_rw_m_s3 = 1.0e-4;    // accel bias random walk, m/s^2 per sqrt(s)
};

struct ShoeConfig {
    // SHOE GLRT (Skog et al. 2010). The window is given in seconds so the same value serves
    // 50-1000 Hz input; it is the nearest odd number of samples, 3..31, or 2 below 71 Hz
    // (shoe_window_samples).
    double window_s = 0.035;
    double sigma_a_m_s2 = 0.01;      // accelerometer noise std assumed by the test
    double sigma_w_rad_s = 0.1 * kPi / 180.0;  // gyro noise std assumed
    double gamma = 1.0e4;            // threshold at swing_ref (and the fixed one when not adaptive)
    // Gait-adaptive threshold: gamma_eff = clamp(gamma * (swing_level / swing_ref)^exponent).
    // swing_level tracks the recent swing-phase peak of the statistic, so a run or a crawl,
    // whose stance is never as still as a walk's, gets a proportionally larger threshold.
    bool adaptive = true;
    double swing_ref = 1.0e7;        // statistic peak of a typical walk
    double exponent = 1.75;
    double gamma_min = 2.0e3;
    double gamma_max = 2.0e6;
    double swing_decay_s = 20.0;     // time constant of the swing-peak envelope
    // Stride-floor term (docs/algorithms.md#stride-floor): a valley is a run of T below
    // swing_level / valley_ratio (the part of a stride between two swings); its minimum is the
    // floor of that stride, and the threshold is at least floor_factor x the last stride's floor,
    // at most swing_level / valley_ratio. A fast walk's stance, never as still as the power law
    // assumes, is then found from the second stride on. floor_factor = 0 switches it off.
    double floor_factor = 3.0;  // on (3) since its stances' ZUPTs are weighed (NavConfig::zupt_floor_sigma_gain): tools/stance-cv fit (docs/results.md#stance-gaits)
    double valley_ratio = 30.0;
    // Minimum stance duration: a run of "still" decisions is used as a stance (ZUPT, ZARU, step
    // events, alignment) only from its sample that makes it at least min_stance_s long (the
    // ceiling of min_stance_s x rate samples); a shorter run is swing. Causal: the start of every
    // stance is delayed by that much, its end is not moved. 0 = every still decision is a stance.
    double min_stance_s = 0.0;  // off by default: chosen so by tools/stance-cv fit (docs/results.md#stance-gaits)
};

// The SHOE window in samples at `rate_hz`: the odd number nearest window_s * rate_hz (a tie, an
// even product, goes up), clamped to [3, max_window], except that a product below 2.5 (35 ms
// under 71 Hz) gives 2. Rounding to the nearest integer and then up to odd made 35 ms at 100 Hz
// a 5-sample 50 ms window, which missed the short stances of running (PyShoe Vicon trials
// decimated to 100 Hz: ARMSE up to 30x the 200 Hz figure; 3 samples: within 1.1x on most,
// tests/realdata/run_rates.py); a 3-sample minimum did the same at 60 Hz (50 ms), where 2
// samples (33 ms) are the nearest to 35 ms (docs/results.md#rates). Rates where the product is
// odd or an exact even number (200, 250, 256, 400 Hz) get the same window as before.
inline int shoe_window_samples(double window_s, double rate_hz, int max_window) {
    const double p = window_s * rate_hz;
    const double k = (p - 1.0) * 0.5 + 0.5;  // w = 2 floor(k) + 1
    long f = static_cast<long>(k);
    if (static_cast<double>(f) > k) --f;  // floor for negative k
    long w = 2 * f + 1;
    if (w < 3) w = 3;
    if (p < 2.5) w = 2;  // 2 is nearer than 3 (and than 1, which is no window)
    if (w > max_window) w = max_window;
    return static_cast<int>(w);
}

// Magnetometer heading aid (docs/algorithms.md#heading-update), run once per stance phase.
// The heading offset's prior std when the site's declination is given (a config file with
// mag.declination_rad): a declination model's error (well under 1 deg) plus what a good
// calibration leaves in the heading (about 2 deg on the simulated boards' calibration loops).
inline constexpr double kOffsetSigmaSiteRad = 3.0 * kPi / 180.0;

struct MagConfig {
    // Heading aid: 0 zupt (none, the default), 1 QSF, 2 iQSF, 3 proposed GLRT.
    std::uint32_t method = 0;
    std::uint32_t window_steps = 3;        // W, steps in the detector window (1..16)
    std::uint32_t min_samples = 3;         // fresh mag samples a stance needs for its features
    bool level_with_ekf = false;           // level with the EKF roll/pitch instead of the accelerometer
    // Start heading unknown: at the first stance the selected detector passes, set the heading to
    // the magnetic one (no gate), turning the trajectory so far with it (initial_yaw_rad is then
    // only the provisional frame); the later passes are gated updates.
    bool initial_heading_from_mag = false;
    double declination_rad = 0.0;          // D, added to the magnetic heading
    // The heading offset delta = psi_mag + D - psi (declination error plus what the calibration
    // leaves) is estimated, a scalar beside the EKF with its own variance, starting at 0 with this
    // std: pi = unknown (the first quasi-static stances set it, relative to the start heading).
    // A config file that gives declination_rad and not this sets kOffsetSigmaSiteRad instead.
    double offset_sigma_rad = kPi;
    double min_field_ut = 10.0;            // plausible |m| of the stance mean (else rejected:
    double max_field_ut = 200.0;           //   saturated, overflowed or a dead sensor)
    // The end of each stance left out of its mean field and specific force: SHOE's causal window
    // (ShoeConfig::window_s) ends a stance only after the toe-off has begun (StanceMagAccumulator).
    double stance_tail_s = 0.035;
    // Proposed GLRT noise model (per step) and threshold: the sigmas are 'insole mag-noise' on
    // the labelled quasi-static stances of simulated mall and office (0.90/1.05 deg,
    // 0.35/0.41 deg, 0.23/0.27 uT, rounded up); gamma is the ROC point Pfa <= 0.05 of
    // 'insole roc' on mall + office at W = 3 (7.65; docs/results.md#mag-noise).
    double sigma_psi_rad = 1.0 * kPi / 180.0;
    double sigma_incl_rad = 0.4 * kPi / 180.0;
    double sigma_mag_ut = 0.25;
    double gamma = 7.5;
    // Optional fourth GLRT term (an extension, docs/algorithms.md#gradient-term): g_k, the step-to-step change
    // of the RMS spread of the eight calibrated magnetometers (uT), a direct measure of the change
    // of the field gradient across the array; T += (1/W) sum g_k^2 / sigma_grad^2. A step without
    // a spread (fewer than 3 magnetometers, a single-IMU recording) contributes 0.
    bool gradient_term = false;
    double sigma_grad_ut = 0.1;
    // QSF / iQSF thresholds (per-step rates), each detector at the 'insole roc' point Pfa <= 0.05
    // on mall + office (docs/results.md#mag-noise: QSF 0.345 / 0.354 uT on the 5-seed sets).
    double qsf_mag_rate_ut = 0.35;
    double iqsf_mag_rate_ut = 1.0;         // iQSF's own magnitude threshold (with the two below)
    double iqsf_heading_rate_rad = 2.0 * kPi / 180.0;
    double iqsf_gyro_rate_rad = 2.0 * kPi / 180.0;
    // Heading measurement.
    // Not the 1.2-1.4 deg RMS of a single detected stance's magnetic heading: its error is
    // correlated over tens of metres of local field, so a sigma that small over-weights each
    // stance. 12 deg is the best of 10/12/15/20 on held-out seeds (mall + office 6-10, each seed
    // on its own calibration loop; docs/results.md#heading-sigma).
    double heading_sigma_rad = 12.0 * kPi / 180.0;
    double gate_chi2 = 6.63;               // innovation gate, chi2(1) at 99 %
    // Consistency fall-back (docs/algorithms.md#heading-consistency). The aid's own innovations
    // cannot show a heading-dependent magnetometer error (a calibration that leaves one, or none
    // at all): the filter follows each fix. So each tested fix is compared with the gyro heading
    // (the INS heading's changes without the magnetic corrections): d = wrap(psi_mag - psi_gyro),
    // q = wrap(d - c)^2 / consistency_sigma_rad^2 with c the running mean of d over the earlier
    // fixes (the last kConsistencyMemory, which follows the gyro's slow drift). Over the last
    // consistency_window fixes (0 = off, at most kMaxConsistencyWindow) the aid is suspended when
    // their mean q exceeds consistency_suspend and resumes when it falls below consistency_resume.
    // Suspended, a fix changes neither the EKF nor the offset; the first K fixes are only tested.
    // The values were fitted on the quiet office's seeds 1-5 (docs/results.md#heading-consistency).
    // On by default (K = 16) since the environments' sweep with clean-field calibrations
    // (docs/results.md#new-user-path): on seeds 1-5 the aid without it was 12-15 % worse than pure
    // ZUPT in the indoor preset (a few stances pass the GLRT there and each one turns the track),
    // with it 0 %; reported on seeds 6-10.
    std::uint32_t consistency_window = 16;
    double consistency_sigma_rad = 2.0 * kPi / 180.0;
    double consistency_suspend = 4.0;
    double consistency_resume = 2.0;
};
inline constexpr std::uint32_t kMaxConsistencyWindow = 16;
inline constexpr std::uint32_t kConsistencyMemory = 64;

// The vertical channel (firmware/nav/include/insole/nav/height_aid.hpp, docs/algorithms.md#height-aid).
inline constexpr int kMaxFloors = 8;
struct FloorHeights {
    double m[kMaxFloors] = {};   // storey levels, metres above the lowest, increasing
    std::uint32_t count = 0;     // 0: none given (levels found from the stance heights)
};
struct HeightConfig {
    bool aid = true;                 // the level-step height constraint (false: classify and count only)
    // A step is level when |rise| <= level_slope_max * max(run, level_min_run_m): 0.04 is about
    // half the 1:12 ramp's slope (0.083). Measured per-step |rise| on level walks: below
    // 0.03 m per step on simulated office/mall and the real loops (docs/results.md#height-aid).
    double level_slope_max = 0.04;
    double level_min_run_m = 0.5;    // a shorter step (turning on the spot) gets this run's tolerance
    double level_sigma_m = 0.01;     // std of a level stance's height about its level's
    // A stair step climbs at least stair_min_rise_m (one tread of 0.12 m or more) at a slope of
    // at least stair_min_slope (a 1:4 ramp is the steepest one walks); otherwise it is a ramp.
    double stair_min_rise_m = 0.12;
    double stair_min_slope = 0.25;
    // A level run is ended by a stair step at once, by ramp steps only when ramp_confirm_steps
    // of them come in a row: a lone step classed ramp between level steps is the level's own
    // per-step drift (real flat walks rise 3-5 cm per step on some sensors, and steps at the top
    // of that spread pass the level slope; docs/notes/height-aid.md), and it takes no level
    // update. A 1:12 ramp is ramp step after ramp step. 1: every ramp step ends the run.
    std::uint32_t ramp_confirm_steps = 2;
    // Floors: storey heights (site.json: "height": {"floor_heights_m": [0, 3.5, 7]}) or, without
    // them, a nominal storey height and the level heights seen so far. A level seen on at least
    // floor_min_steps level steps is a floor level; a new level run within floor_snap_m of one,
    // and within floor_snap_sigmas std of it (the filter's height variance now and when the
    // level was found, and level_sigma_m for each), takes its height (floor_snap_m 0: never).
    FloorHeights floor_heights_m{};
    std::uint32_t start_floor = 0;   // the floor the walk starts on (index into floor_heights_m)
    std::uint32_t floor_min_steps = 6;
    double storey_m = 3.0;
    double floor_snap_m = 0.5;
    double floor_snap_sigmas = 3.0;
    // Lift: the stance-mean vertical specific force (EMA, lift_tau_s) beyond lift_accel_m_s2
    // starts a ride: the ZUPT's vertical axis is off and the height integrates the accelerometer
    // until the force and the vertical speed have been below half that and lift_stop_m_s for
    // lift_settle_s (or lift_max_s, or the foot leaves the stance).
    // A ride can start only once the stance has lasted lift_min_stance_s: a walking stance
    // (0.3-0.7 s) has vertical force transients (heel strike, roll-over) but never lasts that long.
    bool lift_detect = true;
    double lift_min_stance_s = 1.0;
    double lift_accel_m_s2 = 0.25;
    double lift_tau_s = 0.3;
    double lift_stop_m_s = 0.1;
    double lift_settle_s = 1.0;
    double lift_max_s = 120.0;
};

struct NavConfig {
    double gravity_m_s2 = 9.80665;
    SensorNoise noise{};
    ShoeConfig shoe{};
    double zupt_sigma_m_s = 0.005;         // ZUPT pseudo-measurement std of a still window
    double zupt_sigma_gain = 1.0;          // std x (1 + gain T/gamma): weaker near the threshold
    // gamma there is the power-law threshold (ShoeDetector::power_law_threshold), not the one the
    // stride floor raised. A stance sample that only the floor admits (ShoeDetector::floor_only:
    // T >= gamma) counts as a stance (steps, stance flag) but is a foot still rolling, often at
    // tens of deg/s (docs/notes/stance-gaits.md): its std is further x (1 + zupt_floor_sigma_gain
    // (T/gamma - 1)), a weak velocity measurement rather than a zero; those samples take no ZARU
    // (the ZARU's gate refuses a rolling foot anyway). 0: no further weighting. 10: chosen with
    // the floor's parameters by tools/stance-cv fit (docs/results.md#stance-gaits).
    double zupt_floor_sigma_gain = 10.0;
    // T in that std is max(T, the newest sample's own term) instead of the window mean alone.
    // The causal window releases a stance only when the mean over its W samples passes gamma, so
    // the first samples of a toe-off get full-weight ZUPTs while the foot already moves (simulated
    // straight: ~8 samples a stride, up to 30 mm/s, mostly upward), and the filter turns those
    // innovations into tilt, accel bias and height: a steady sinking of the height
    // (docs/notes/vertical-drift.md). The stance decision itself is unchanged. Off by default
    // until the horizontal tables are re-measured with it: it takes two thirds of the simulated
    // sinking away but moves pure-ZUPT mall seeds 1 and 4 by +1.05 and +1.49 m horizontally.
    bool zupt_sigma_newest = false;
    // Zero angular-rate update (ZARU) in stance: a still foot's gyro reads its own bias, which
    // makes the z (heading) part observable; ZUPTs reach only x and y, through the tilt. A stance
    // sample whose bias-corrected rate exceeds `zaru_gate_rad_s` is not used: in a walking stance
    // the foot rolls and pivots (pyshoe_vicon's walking stances: a median of 6.5 deg/s), so what
    // passes are standstills and the quiet moments of a stance. The passing samples are averaged
    // over blocks of `zaru_block_s` (and the stance's last, partial block), one update per block,
    // with std sigma_1s / sqrt(the block's time span): what passes is mostly slow sway,
    // correlated from sample to sample, so the information grows with time, not with the count.
    // sigma_1s = `zaru_sigma_1s_rad_s`: 0.0025 rad/s is pyshoe_vicon's 0.0022 (the std of a
    // stance's mean passing rate, per second of it: `tools/score stance-rate`), rounded up; the
    // other four sets give 0.0014-0.0038 (docs/results.md#zaru). <= 0: off.
    double zaru_sigma_1s_rad_s = 0.0025;
    double zaru_gate_rad_s = 2.0 * kPi / 180.0;
    double zaru_block_s = 0.025;
    // Initial error-state standard deviations.
    double init_att_rp_rad = 0.5 * kPi / 180.0;
    double init_att_yaw_rad = 0.1 * kPi / 180.0;
    double init_pos_m = 1.0e-5;
    double init_vel_m_s = 1.0e-5;
    double init_gyro_bias_rad_s = 0.0005;  // after the alignment's own bias estimate
    double init_accel_bias_m_s2 = 0.05;
    // Coarse alignment: the first `align_s` seconds that pass the stance test.
    double align_s = 0.5;
    // The alignment's gyro bias. The still run's mean gyro m is the bias only if the foot was
    // really still: a fidgeting start passes the stance test too (docs/algorithms.md#coarse-alignment),
    // and then m is the foot's slow rotation, whose z part no ZUPT ever corrects. So the run is
    // cut into blocks of `align_block_s`; the scatter of their means gives m's standard error
    // se (per axis), and the bias is the MAP estimate under a zero-mean prior of std
    // `gyro_bias_prior_rad_s`: m p^2 / (p^2 + se^2). A still start (se << p) keeps m; with
    // fewer than 2 blocks, or p <= 0, m is used as it is. 0.5 deg/s is the per-IMU turn-on bias
    // of the board file (sim/boards/insole_v1.json), not fitted to a recording.
    double gyro_bias_prior_rad_s = 0.5 * kPi / 180.0;
    double align_block_s = 0.1;
    // A foot turning steadily through the still run has block means that agree, so the scatter
    // cannot see it (the stance test passes rotation up to several deg/s). A mean rate beyond
    // `align_rate_sigmas` prior stds on an axis is taken as motion, not bias: u^2 = m^2 joins se^2
    // in the shrinkage, m p^2 / (p^2 + se^2 + u^2) (so the bias is about the prior's mean, 0), and
    // the start is flagged not still. 3: a 3-sigma bias of this sensor still passes untouched; not fitted
    // to a recording. <= 0: off.
    double align_rate_sigmas = 3.0;
    double align_max_s = 30.0;             // give up waiting for stillness and start anyway
    double initial_yaw_rad = 0.0;
    double step_min_swing_s = 0.15;        // a stance after a shorter swing is not a new step
    // A stance the detector reports at most false_stance_swing_s after the last one ended, while
    // the INS horizontal speed is above false_stance_speed_m_s, may be mid-swing: it is held back
    // until it has lasted false_stance_confirm_s (then used, that much late); one that ends sooner
    // is swing to the navigator (no ZUPT, ZARU, step or stance flag; counted,
    // HealthCounters::false_stances_rejected). A running foot at the top of its back-swing turns
    // over slowly and passes the stance test for 10-45 ms about 0.2 s after toe-off, still moving
    // at 2-3 m/s (mti_g710_foot straight_run_50_foot1: 16 of its 42 stances); its ZUPT cut the
    // stride short (distance -33 %) and taught the gyro bias the swing. Right after a ZUPT the
    // velocity is known to cm/s, so the speed is a trustworthy witness only early in a swing, and
    // only there is it used: a long swing that ends in a corrupted velocity must still get its
    // stance (docs/results.md#false-stance). Swing or speed 0: off; confirmation 0: refused outright.
    double false_stance_swing_s = 0.3;
    double false_stance_speed_m_s = 1.0;
    double false_stance_confirm_s = 0.05;
    double max_dt_s = 0.1;                 // a larger gap is counted; its sample spans one nominal dt, P grows over the gap
    std::uint32_t reorthonormalize_every = 256;
    MagConfig mag{};
    HeightConfig height{};
};

}  // namespace insole::nav
