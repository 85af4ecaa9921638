// Stance-phase magnetic features (ALGORITHMS.md section 4): calibration applied to a stance's
// mean field, levelling with the stance roll/pitch, magnetic heading, inclination, magnitude.
// Pure functions and plain structs: no heap, no exceptions.
#pragma once

#include <cmath>
#include <cstdint>

#include "insole/nav/detmath.hpp"
#include "insole/nav/types.hpp"

namespace insole::nav {

template <typename S> using Vec2 = Eigen::Matrix<S, 2, 1>;
template <typename S> using Mat2 = Eigen::Matrix<S, 2, 2>;

// Wrap an angle into [-pi, pi). Correct for any finite input (not just one turn away).
template <typename S> S wrap_pi(S a) {
    const S pi = S(3.14159265358979323846);
    const S two_pi = S(2) * pi;
    if (a >= -pi && a < pi) return a;
    using std::floor;
    a -= two_pi * floor((a + pi) / two_pi);
    if (a >= pi) a -= two_pi;  // round-off at the boundary
    if (a < -pi) a += two_pi;
    return a;
}

// Magnetometer calibration of the fused field. Two kinds, applied in this order:
//  spatial (3-D ellipsoid fit): m_cal = matrix3 (m_body - offset3), in the body frame;
//  planar  (2-D, paper 2.3):   [X_h, Y_h]_cal = matrix2 ([X_h, Y_h] - offset2), after levelling.
// The identity (both off) leaves the field as measured.
template <typename S> struct MagCalibration {
    bool spatial = false;
    Vec3<S> offset3 = Vec3<S>::Zero();
    Mat3<S> matrix3 = Mat3<S>::Identity();
    bool planar = false;
    Vec2<S> offset2 = Vec2<S>::Zero();
    Mat2<S> matrix2 = Mat2<S>::Identity();
    // Descriptive: ellipse semi-axes (uT) and major-axis angle (rad) of the fitted distortion.
    S a = S(0), b = S(0), alpha = S(0);

    template <typename T> MagCalibration<T> cast() const {
        MagCalibration<T> c;
        c.spatial = spatial;
        c.offset3 = offset3.template cast<T>();
        c.matrix3 = matrix3.template cast<T>();
        c.planar = planar;
        c.offset2 = offset2.template cast<T>();
        c.matrix2 = matrix2.template cast<T>();
        c.a = static_cast<T>(a);
        c.b = static_cast<T>(b);
        c.alpha = static_cast<T>(alpha);
        return c;
    }
};

// Roll and pitch of a mean specific force at rest (paper eq. 4, NED / specific-force form).
template <typename S> Vec2<S> roll_pitch_from_accel(const Vec3<S>& f) {
    using detmath::atan2;
    using std::sqrt;
    return Vec2<S>(atan2(-f.y(), -f.z()), atan2(f.x(), sqrt(f.y() * f.y() + f.z() * f.z())));
}

// Levelling (paper eq. 3, 5): the body-frame field rotated into the local level frame of heading
// zero, i.e. [X_h, Y_h, Z_h] = Ry(pitch) Rx(roll) m.
template <typename S> Vec3<S> level_field(const Vec3<S>& m, S roll, S pitch) {
    using detmath::cos;
    using detmath::sin;
    const S cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch);
    return Vec3<S>(m.x() * cp + m.y() * sr * sp + m.z() * cr * sp,  //
                   m.y() * cr - m.z() * sr,                          //
                   -m.x() * sp + m.y() * sr * cp + m.z() * cr * cp);
}

// Features of one stance phase.
template <typename S> struct MagStanceFeatures {
    std::int64_t t_us = 0;            // time the stance ended
    std::uint32_t mag_samples = 0;    // fresh magnetometer samples averaged
    Vec3<S> mean_body = Vec3<S>::Zero();  // mean raw field, body frame, uT (before calibration)
    Vec3<S> levelled = Vec3<S>::Zero();   // calibrated and levelled [X_h, Y_h, Z_h], uT
    Vec2<S> roll_pitch = Vec2<S>::Zero(); // attitude used for the levelling, rad
    S heading = S(0);                 // psi_mag = wrap(atan2(-Y_h, X_h) + D), rad
    S inclination = S(0);             // atan2(Z_h, |(X_h, Y_h)|), rad, positive down
    S magnitude = S(0);               // |m| after calibration, uT
    S ins_heading = S(0);             // EKF heading at this stance (before any heading update), rad
    S gyro_heading = S(0);            // heading integrated without magnetic corrections, rad
    bool valid = false;               // enough samples and a plausible magnitude
};

// Calibrated field in the body frame (spatial part only).
template <typename S> Vec3<S> apply_spatial(const MagCalibration<S>& c, const Vec3<S>& m) {
    return c.spatial ? Vec3<S>(c.matrix3 * (m - c.offset3)) : m;
}

// Calibrated, levelled field (both parts).
template <typename S>
Vec3<S> calibrated_levelled(const MagCalibration<S>& c, const Vec3<S>& m_body, S roll, S pitch) {
    Vec3<S> h = level_field(apply_spatial(c, m_body), roll, pitch);
    if (c.planar) h.template head<2>() = c.matrix2 * (h.template head<2>() - c.offset2);
    return h;
}

// Heading, inclination and magnitude of a calibrated levelled field.
template <typename S> void heading_features(const Vec3<S>& h, S declination, MagStanceFeatures<S>& f) {
    using detmath::atan2;
    using std::sqrt;
    f.levelled = h;
    const S horiz = sqrt(h.x() * h.x() + h.y() * h.y());
    f.heading = wrap_pi(atan2(-h.y(), h.x()) + declination);
    f.inclination = atan2(h.z(), horiz);
    f.magnitude = h.norm();
}

// Streaming accumulator of one stance phase: the mean field over the frames that carry a fresh
// magnetometer sample, the mean specific force over every stance frame.
template <typename S> class StanceMagAccumulator {
public:
    // Eigen's fixed vectors are not zeroed by their default constructor: the per-magnetometer
    // sums must be, or the first stance (when navigation starts in one, without the reset at
    // a stance's first sample) reads indeterminate values.
    StanceMagAccumulator() { reset(); }
    void reset() {
        mag_sum_.setZero();
        acc_sum_.setZero();
        for (int i = 0; i < kMagArrayMax; ++i) dev_sum_[i].setZero();
        mask_ = 0;
        mask_steady_ = true;
        mag_n_ = 0;
        acc_n_ = 0;
    }
    void add(const ImuSample<S>& in) {
        acc_sum_ += in.accel;
        ++acc_n_;
        if (!in.mag_valid) return;
        using std::isfinite;
        if (!isfinite(in.mag.x()) || !isfinite(in.mag.y()) || !isfinite(in.mag.z())) return;
        mag_sum_ += in.mag;
        ++mag_n_;
        if (mag_n_ == 1) mask_ = in.mag_mask;
        if (in.mag_mask != mask_) mask_steady_ = false;  // the set changed: deviations not comparable
        for (int i = 0; i < kMagArrayMax; ++i)
            if ((in.mag_mask & (1u << i)) != 0) dev_sum_[i] += in.mag_dev[i];
    }
    std::uint32_t mag_samples() const { return mag_n_; }
    std::uint32_t samples() const { return acc_n_; }
    Vec3<S> mean_mag() const { return mag_n_ ? Vec3<S>(mag_sum_ / S(mag_n_)) : Vec3<S>::Zero(); }
    Vec3<S> mean_accel() const { return acc_n_ ? Vec3<S>(acc_sum_ / S(acc_n_)) : Vec3<S>::Zero(); }
    // Spread of the stance-mean fields of the array's magnetometers: sqrt((1/n) sum_i |mean d_i|^2),
    // uT (d_i: ImuSample::mag_dev). Sensor noise averages down by sqrt(samples); a field gradient G
    // adds |G (r_i - r_mean)|. Valid when the same >= 3 magnetometers were used all stance long.
    bool spread_valid() const {
        using std::isfinite;
        return mask_ok() && isfinite(raw_spread());
    }
    // 0 when !spread_valid() (including a non-finite deviation).
    S spread() const {
        if (!mask_ok()) return S(0);
        using std::isfinite;
        const S s = raw_spread();
        return isfinite(s) ? s : S(0);
    }

private:
    // The same >= 3 magnetometers were used all stance long.
    bool mask_ok() const {
        int n = 0;
        for (int i = 0; i < kMagArrayMax; ++i)
            if ((mask_ & (1u << i)) != 0) ++n;
        return mag_n_ > 0 && mask_steady_ && n >= 3;
    }
    S raw_spread() const {
        using std::sqrt;
        S ss = S(0);
        int n = 0;
        for (int i = 0; i < kMagArrayMax; ++i)
            if ((mask_ & (1u << i)) != 0) {
                ss += (dev_sum_[i] / S(mag_n_)).squaredNorm();
                ++n;
            }
        return n > 0 ? S(sqrt(ss / S(n))) : S(0);
    }

    Vec3<S> mag_sum_ = Vec3<S>::Zero();
    Vec3<S> acc_sum_ = Vec3<S>::Zero();
    Vec3<S> dev_sum_[kMagArrayMax];  // zeroed by the constructor's reset()
    std::uint8_t mask_ = 0;
    bool mask_steady_ = true;
    std::uint32_t mag_n_ = 0;
    std::uint32_t acc_n_ = 0;
};

}  // namespace insole::nav
