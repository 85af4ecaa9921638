// The magnetic heading aid of a stance that just ended (Navigator::finish_stance and what it calls),
// and Navigator::set_heading_from_mag (MagConfig::initial_heading_from_mag), at most once per run.
// In a unit of their own: inside navigator.cpp they changed how GCC inlined the per-sample path on
// the Cortex-M4 (set_heading_from_mag: pade_rotation doubled in size, +342 instructions per frame,
// over the 12 000 target; the heading aid split into named functions: the mechanization's 3x3
// product was no longer inlined, +182 per frame).
#include "insole/nav/navigator.hpp"

#include <cmath>

namespace insole::nav {

// The stance that just ended: its mean field's features, the detectors' decisions and, when the
// selected one passes, a heading update.
template <typename S, CovariancePredict Pol> void Navigator<S, Pol>::finish_stance(NavOutput<S>& out) {
    const MagConfig& mc = cfg_.mag;
    out.heading_suspended = false;  // set again only when this stance's fix is tested
    if (mag_.acc.mag_samples() < (mc.min_samples < 1u ? 1u : mc.min_samples)) {
        // A real step's stance without magnetic data (dead or absent magnetometer) breaks the
        // detector's chain of consecutive steps; a short blip in the swing is ignored.
        if (mag_.acc.samples() >= mag_.min_stance_samples) {
            ++health_.mag_stances_missing;
            mag_.qsf.reset();
        }
        return;
    }
    const Vec3<S> ins_euler = euler_from_dcm(x_.C);
    const S ins_yaw = ins_euler.z();
    stance_headings(ins_yaw, out);
    MagStanceFeatures<S> f;
    if (!stance_mag_features(ins_euler, out, f)) return;
    out.mag_valid = true;
    ++health_.mag_stances;
    out.mag_spread = mag_.acc.spread();
    out.mag_spread_valid = mag_.acc.spread_valid();
    const QsfDecision<S> d =
        mag_.qsf.push(f.heading, mag_.gyro_heading, f.inclination, f.magnitude, out.mag_spread, out.mag_spread_valid);
    out.mag_glrt = d.glrt;
    out.det_qsf = d.qsf;
    out.det_iqsf = d.iqsf;
    out.det_proposed = d.proposed;
    if (mag_.aid == HeadingAid::None || !d.passed(mag_.aid)) return;
    ++health_.heading_detections;
    heading_update(f.heading, ins_yaw, out);
}

// The stance's mean field, the INS heading, and the gyro heading: the INS heading's changes from
// stance to stance without the magnetic corrections.
template <typename S, CovariancePredict Pol> void Navigator<S, Pol>::stance_headings(S ins_yaw, NavOutput<S>& out) {
    out.mag_event = true;
    out.mag_mean_body = mag_.acc.mean_mag();
    out.ins_heading = ins_yaw;
    if (!mag_.have_gyro_heading) {
        mag_.gyro_heading = ins_yaw;
        mag_.have_gyro_heading = true;
    } else {
        mag_.gyro_heading = wrap_pi(mag_.gyro_heading + wrap_pi(ins_yaw - mag_.yaw_after_stance));
    }
    mag_.yaw_after_stance = ins_yaw;
    out.gyro_heading = mag_.gyro_heading;
}

// The calibrated, levelled features of the stance's mean field; false (counted, and the detector
// chain broken) when the field is implausible.
template <typename S, CovariancePredict Pol>
bool Navigator<S, Pol>::stance_mag_features(const Vec3<S>& ins_euler, NavOutput<S>& out, MagStanceFeatures<S>& f) {
    const MagConfig& mc = cfg_.mag;
    const Vec2<S> rp = mc.level_with_ekf ? Vec2<S>(ins_euler.x(), ins_euler.y())
                                         : roll_pitch_from_accel(mag_.acc.mean_accel());
    heading_features(calibrated_levelled(mag_.cal, out.mag_mean_body, rp.x(), rp.y()), S(mc.declination_rad), f);
    out.mag_levelled = f.levelled;
    out.mag_heading = f.heading;
    out.mag_inclination = f.inclination;
    out.mag_magnitude = f.magnitude;
    // The raw mean must be plausible too: a saturated or stuck sensor can calibrate to anything.
    const S raw = out.mag_mean_body.norm();
    using std::isfinite;
    if (!isfinite(f.magnitude) || !(raw >= S(mc.min_field_ut) && raw <= S(mc.max_field_ut)) ||
        !(f.magnitude >= S(mc.min_field_ut) && f.magnitude <= S(mc.max_field_ut))) {
        ++health_.mag_rejected_magnitude;
        mag_.qsf.reset();
        return false;
    }
    return true;
}

// Heading measurement psi_mag = psi + delta + noise, psi = atan2(C21, C11), delta the heading
// offset (estimated beside the EKF, MagConfig::offset_sigma_rad): z = wrap(psi_mag - delta - psi_ins),
// Jacobian [the filter's yaw row on eps (n frame), 1 on delta], innovation variance
// h P h' + P_delta + R. The EKF takes the update with R + P_delta. delta is not updated from this
// innovation (a split that drops the cross-covariance let each fix feed the gyro drift into
// delta, docs/results.md#offset-filter) but by its own filter, from the fix against the gyro
// heading (update_offset), the warm-up's tested fixes included. None near pitch +-90 deg, where
// yaw is undefined. The first one may set the start heading instead
// (MagConfig::initial_heading_from_mag): the frame is then magnetic and delta stays 0.
template <typename S, CovariancePredict Pol> void Navigator<S, Pol>::heading_update(S mag_heading, S ins_yaw, NavOutput<S>& out) {
    const MagConfig& mc = cfg_.mag;
    const S c11 = x_.C(0, 0), c21 = x_.C(1, 0);
    if (!(c11 * c11 + c21 * c21 > S(1e-6))) return;
    const S r = S(mc.heading_sigma_rad * mc.heading_sigma_rad);
    if (mc.initial_heading_from_mag && health_.heading_initialised == 0u) {
        set_heading_from_mag(mag_heading, ins_yaw, r, out);
        return;
    }
    Eigen::Matrix<S, 1, State::size> h = Eigen::Matrix<S, 1, State::size>::Zero();
    h.template middleCols<3>(State::att.idx) = ErrorStateEkf<S, Pol>::yaw_row(x_.C);
    const S z = wrap_pi(mag_heading - mag_.offset - ins_yaw);
    out.heading_innovation = z;
    const S innov_var = h.lazyProduct(ekf_.P()).dot(h) + mag_.offset_var + r;  // lazy: no GEMV heap fallback
    if (heading_suspended(mag_heading, out)) {
        // The warm-up's tested fixes still teach the offset (not the EKF).
        if (mag_.warming && z * z <= S(mc.gate_chi2) * innov_var) update_offset(mag_heading, r);
        return;
    }
    if (!(z * z <= S(mc.gate_chi2) * innov_var)) {
        ++health_.heading_rejected_gate;
        return;
    }
    VecN<S> dx;
    if (ekf_.update_scalar(h, z, r + mag_.offset_var, dx) == UpdateStatus::Applied) {
        ErrorStateEkf<S, Pol>::inject(x_, dx);
        ++health_.heading_updates;
        out.qsf = true;
        mag_.yaw_after_stance = euler_from_dcm(x_.C).z();
        update_offset(mag_heading, r);  // after the EKF has used the offset from before this fix
    }
}

// The offset's estimator takes this fix against the gyro heading (HeadingOffsetFilter), after
// the EKF's update has used the estimate from before it.
// Out of line: inlined, it took heading_update from 1.1 to 2.7 kB and the heel image over its flash
// target.
template <typename S, CovariancePredict Pol>
[[gnu::noinline]] void Navigator<S, Pol>::update_offset(S mag_heading, S r) {
    const S t = S(clock_.since_first_s(clock_.last_us()));
    mag_.off.predict(t - mag_.off_t, mag_.off_qc, mag_.off_qb);
    mag_.off_t = t;
    mag_.off.update(wrap_pi(mag_heading - mag_.gyro_heading), r);
    mag_.offset = mag_.off.offset();
    mag_.offset_var = mag_.off.offset_var();
}

// The consistency fall-back (MagConfig::consistency_window): this fix's q against the gyro
// heading into the window; true (counted, the fix not applied) while the window's mean q says the
// magnetic heading disagrees with the gyro's by more than a constant. It suspends only on a full
// window and resumes, with hysteresis, on the last K fixes; the aid starts once the first K
// fixes are consistent (they are tested, not applied).
template <typename S, CovariancePredict Pol> bool Navigator<S, Pol>::heading_suspended(S mag_heading, NavOutput<S>& out) {
    const MagConfig& mc = cfg_.mag;
    const std::uint32_t k = mc.consistency_window < kMaxConsistencyWindow ? mc.consistency_window : kMaxConsistencyWindow;
    out.heading_suspended = false;
    if (k == 0u) return false;
    HeadingAidState& m = mag_;
    const S d = wrap_pi(mag_heading - m.gyro_heading);
    const S e = m.mag_gyro_n == 0u ? S(0) : wrap_pi(d - m.mag_gyro_mean);
    if (m.mag_gyro_n < kConsistencyMemory) ++m.mag_gyro_n;
    m.mag_gyro_mean = m.mag_gyro_n == 1u ? d : wrap_pi(m.mag_gyro_mean + e / S(m.mag_gyro_n));
    const S q = e * e / S(mc.consistency_sigma_rad * mc.consistency_sigma_rad);
    out.heading_nis = q;
    m.nis[m.nis_next] = q;
    m.nis_next = m.nis_next + 1u >= k ? 0u : m.nis_next + 1u;
    if (m.nis_count < k) ++m.nis_count;
    m.warming = m.nis_count < k;
    if (m.nis_count < k) {  // not yet shown consistent: the first K fixes are only tested
        ++health_.heading_suspended;
        out.heading_suspended = true;
        return true;
    }
    S sum = S(0);
    for (std::uint32_t i = 0; i < k; ++i) sum += m.nis[i];
    const S kk = S(k);
    if (!m.suspended && !(sum <= S(mc.consistency_suspend) * kk)) {  // a NaN q suspends too
        m.suspended = true;
        ++health_.heading_suspensions;
    } else if (m.suspended && sum < S(mc.consistency_resume) * kk) {
        m.suspended = false;
    }
    if (!m.suspended) return false;
    ++health_.heading_suspended;
    out.heading_suspended = true;
    return true;
}

// The start heading was a guess: turn the whole navigation frame (attitude, the trajectory so far
// about its origin, velocity, the step bookkeeping) and the covariance onto the magnetic heading.
template <typename S, CovariancePredict Pol>
void Navigator<S, Pol>::set_heading_from_mag(S mag_heading, S ins_yaw, S var_yaw, NavOutput<S>& out) {
    const S dpsi = wrap_pi(mag_heading - ins_yaw);
    const Mat3<S> R = dcm_from_euler(S(0), S(0), dpsi);
    x_.C = R * x_.C;
    x_.p = R * x_.p;
    x_.v = R * x_.v;
    steps_.reframe(R, dpsi);
    ekf_.reframe_heading(R, x_.p, x_.v, var_yaw, x_.C);
    health_.heading_initialised = 1u;
    mag_.offset = S(0);  // the frame is magnetic now: no offset to it
    mag_.offset_var = S(0);
    mag_.off.magnetic_frame();
    out.heading_innovation = dpsi;
    out.qsf = true;
    mag_.yaw_after_stance = euler_from_dcm(x_.C).z();
}

#define INSOLE_NAV_HEADING_AID(S, P)                                                                   \
    template void Navigator<S, P>::finish_stance(NavOutput<S>&);                                       \
    template void Navigator<S, P>::stance_headings(S, NavOutput<S>&);                                  \
    template bool Navigator<S, P>::stance_mag_features(const Vec3<S>&, NavOutput<S>&, MagStanceFeatures<S>&); \
    template void Navigator<S, P>::heading_update(S, S, NavOutput<S>&);                                \
    template bool Navigator<S, P>::heading_suspended(S, NavOutput<S>&);                                \
    template void Navigator<S, P>::update_offset(S, S);
INSOLE_NAV_HEADING_AID(float, CovariancePredict::Structured)
INSOLE_NAV_HEADING_AID(double, CovariancePredict::Structured)
INSOLE_NAV_HEADING_AID(float, CovariancePredict::Dense)
INSOLE_NAV_HEADING_AID(double, CovariancePredict::Dense)
#undef INSOLE_NAV_HEADING_AID
template void Navigator<float>::set_heading_from_mag(float, float, float, NavOutput<float>&);
template void Navigator<double>::set_heading_from_mag(double, double, double, NavOutput<double>&);
template void Navigator<float, CovariancePredict::Dense>::set_heading_from_mag(float, float, float, NavOutput<float>&);
template void Navigator<double, CovariancePredict::Dense>::set_heading_from_mag(double, double, double,
                                                                                NavOutput<double>&);

}  // namespace insole::nav
