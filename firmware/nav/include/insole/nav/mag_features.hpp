// Stance-phase magnetic features (docs/algorithms.md#mag-features): calibration applied to a stance's
// mean field, levelling with the stance roll/pitch, magnetic heading, inclination, magnitude.
// Pure functions and plain structs: no heap, no exceptions.
#pragma once

#include <cmath>
#include <cstdint>

#include "insole/nav/angles.hpp"
#include "insole/nav/detmath.hpp"
#include "insole/nav/types.hpp"

namespace insole::nav {

template <typename S> using Vec2 = Eigen::Matrix<S, 2, 1>;
template <typename S> using Mat2 = Eigen::Matrix<S, 2, 2>;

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
//
// The stance's last `tail` samples are left out of the means. SHOE's window is causal, so a
// stance is declared over only once the moving samples outweigh the still ones in the window:
// its last samples are the toe-off, the foot already accelerating forwards and pitching up.
// Averaged in, they tilt the accelerometer's levelling by a gait-dependent ~0.2 deg, which the
// vertical field (44 uT) turns into a one-cycle heading error of ~0.4 deg on the simulated mall
// that the calibration loop's slower gait does not have (docs/algorithms.md#mag-features).
// The sums are snapshotted every `every_` samples into a ring of kSnapshots; the means come from
// the newest snapshot at least `tail` samples old, so the tail left out is tail..tail+every_-1
// samples. A stance too short for one (< tail + every_ samples) uses all its samples.
template <typename S> class StanceMagAccumulator {
public:
    static constexpr int kSnapshots = 4;
    // Eigen's fixed vectors are not zeroed by their default constructor: the per-magnetometer
    // sums must be, or the first stance (when navigation starts in one, without the reset at
    // a stance's first sample) reads indeterminate values.
    StanceMagAccumulator() { reset(); }
    // tail: samples at the end of a stance left out of the means (0: none).
    void configure(std::uint32_t tail) {
        tail_ = tail;
        every_ = tail == 0u ? 1u : (tail + kSnapshots - 2u) / (kSnapshots - 1u);
        reset();
    }
    // The snapshots need no clearing: used() reads only those written since the reset.
    void reset() { cur_.clear(); }
    void add(const ImuSample<S>& in) {
        cur_.add(in);
        if (tail_ != 0u && cur_.acc_n % every_ == 0u) snap_[(cur_.acc_n / every_) % kSnapshots] = cur_;
    }
    std::uint32_t mag_samples() const { return used().mag_n; }
    // Every sample of the stance, the tail included: whether it was a real step's stance.
    std::uint32_t samples() const { return cur_.acc_n; }
    // Samples the means are over.
    std::uint32_t used_samples() const { return used().acc_n; }
    Vec3<S> mean_mag() const {
        const Sums& u = used();
        return u.mag_n ? Vec3<S>(u.mag_sum / S(u.mag_n)) : Vec3<S>::Zero();
    }
    Vec3<S> mean_accel() const {
        const Sums& u = used();
        return u.acc_n ? Vec3<S>(u.acc_sum / S(u.acc_n)) : Vec3<S>::Zero();
    }
    // Spread of the stance-mean fields of the array's magnetometers: sqrt((1/n) sum_i |mean d_i|^2),
    // uT (d_i: ImuSample::mag_dev). Sensor noise averages down by sqrt(samples); a field gradient G
    // adds |G (r_i - r_mean)|. Valid when the same >= 3 magnetometers were used all stance long.
    bool spread_valid() const {
        using std::isfinite;
        return used().mask_ok() && isfinite(used().raw_spread());
    }
    // 0 when !spread_valid() (including a non-finite deviation).
    S spread() const {
        const Sums& u = used();
        if (!u.mask_ok()) return S(0);
        using std::isfinite;
        const S s = u.raw_spread();
        return isfinite(s) ? s : S(0);
    }

private:
    struct Sums {
        Vec3<S> mag_sum;
        Vec3<S> acc_sum;
        Vec3<S> dev_sum[kMagArrayMax];
        std::uint8_t mask;
        bool mask_steady;
        std::uint32_t mag_n;
        std::uint32_t acc_n;
        void clear() {
            mag_sum.setZero();
            acc_sum.setZero();
            for (int i = 0; i < kMagArrayMax; ++i) dev_sum[i].setZero();
            mask = 0;
            mask_steady = true;
            mag_n = 0;
            acc_n = 0;
        }
        void add(const ImuSample<S>& in) {
            acc_sum += in.accel;
            ++acc_n;
            if (!in.mag_valid) return;
            using std::isfinite;
            if (!isfinite(in.mag.x()) || !isfinite(in.mag.y()) || !isfinite(in.mag.z())) return;
            mag_sum += in.mag;
            ++mag_n;
            if (mag_n == 1) mask = in.mag_mask;
            if (in.mag_mask != mask) mask_steady = false;  // the set changed: deviations not comparable
            for (int i = 0; i < kMagArrayMax; ++i)
                if ((in.mag_mask & (1u << i)) != 0) dev_sum[i] += in.mag_dev[i];
        }
        // The same >= 3 magnetometers were used all stance long.
        bool mask_ok() const {
            int n = 0;
            for (int i = 0; i < kMagArrayMax; ++i)
                if ((mask & (1u << i)) != 0) ++n;
            return mag_n > 0 && mask_steady && n >= 3;
        }
        S raw_spread() const {
            using std::sqrt;
            S ss = S(0);
            int n = 0;
            for (int i = 0; i < kMagArrayMax; ++i)
                if ((mask & (1u << i)) != 0) {
                    ss += (dev_sum[i] / S(mag_n)).squaredNorm();
                    ++n;
                }
            return n > 0 ? S(sqrt(ss / S(n))) : S(0);
        }
    };
    // The newest snapshot at least tail_ samples old; the whole stance when there is none, or
    // when the stance's part before the tail had no magnetometer sample.
    const Sums& used() const {
        if (tail_ == 0u || cur_.acc_n < tail_ + every_) return cur_;
        const std::uint32_t k = (cur_.acc_n - tail_) / every_;  // >= 1; its snapshot is in the ring
        const Sums& s = snap_[k % kSnapshots];
        return s.mag_n > 0u ? s : cur_;
    }

    Sums cur_;
    Sums snap_[kSnapshots];
    std::uint32_t tail_ = 0;
    std::uint32_t every_ = 1;
};

// The heading offset together with the gyro heading's drift: a 3-state Kalman filter [delta, c, b]
// beside the EKF, one update per fix. psi_gyro (the INS heading's changes without the magnetic
// corrections) is the truth plus a drift c, zero at the start (the frame is the start heading's),
// growing at a rate b (a random walk) with white noise; a fix gives d = wrap(psi_mag - psi_gyro) =
// delta - c + v. Unlike a scalar share of the EKF's innovation (the split it replaced), it keeps
// what separates a constant offset from a drift: the time at which each fix came.
template <typename S> class HeadingOffsetFilter {
public:
    void init(S delta_var, S c_var, S b_var) {
        for (int r = 0; r < 3; ++r) {
            x_[r] = S(0);
            for (int c = 0; c < 3; ++c) P_[r][c] = S(0);
        }
        P_[0][0] = delta_var;
        P_[1][1] = c_var;
        P_[2][2] = b_var;
    }
    // To a fix dt seconds after the previous one: c += b dt; q_c, q_b per second.
    void predict(S dt, S q_c, S q_b) {
        if (!(dt > S(0))) return;
        x_[1] += x_[2] * dt;
        for (int c = 0; c < 3; ++c) P_[1][c] += dt * P_[2][c];  // F P, F = I + dt e1 e2'
        for (int r = 0; r < 3; ++r) P_[r][1] += dt * P_[r][2];  // (F P) F'
        P_[1][1] += q_c * dt;
        P_[2][2] += q_b * dt;
    }
    // d = wrap(psi_mag - psi_gyro), r its variance. Plain loops: the Cortex-M4 image's flash.
    void update(S d, S r) {
        const S y = wrap_pi(d - (x_[0] - x_[1]));
        S ph[3];  // P H', H = [1 -1 0]
        for (int k = 0; k < 3; ++k) ph[k] = P_[k][0] - P_[k][1];
        const S s = ph[0] - ph[1] + r;
        if (!(s > S(0))) return;
        for (int a = 0; a < 3; ++a) {
            const S k = ph[a] / s;
            x_[a] += k * y;
            for (int b = 0; b < 3; ++b) P_[a][b] -= k * ph[b];
        }
        x_[0] = wrap_pi(x_[0]);
        for (int a = 0; a < 3; ++a)
            for (int b = a + 1; b < 3; ++b) P_[a][b] = P_[b][a] = S(0.5) * (P_[a][b] + P_[b][a]);
    }
    void magnetic_frame() {  // the start heading came from the magnetometer: delta is 0, exactly
        x_[0] = S(0);
        for (int k = 0; k < 3; ++k) P_[0][k] = P_[k][0] = S(0);
    }
    S offset() const { return x_[0]; }
    S offset_var() const { return P_[0][0]; }

private:
    S x_[3] = {};
    S P_[3][3] = {};
};

}  // namespace insole::nav
