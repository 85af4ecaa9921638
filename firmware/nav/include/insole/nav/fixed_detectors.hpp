// Fixed-point (integer) versions of the SHOE zero-velocity test with its gait-adaptive threshold
// (shoe.hpp) and of the per-stance quasi-static-field detectors QSF / iQSF / proposed GLRT
// (qsf_detector.hpp). Same inputs, same windows, same decisions as the float code to within the
// quantisation below; header-only, freestanding (<cstdint> only: no libm, no heap, no
// exceptions), so the Cortex-M4 image and the host build compile the same integer code and give
// bit-identical results.
//
// Q formats (value = integer * 2^-Q), ranges and overflow handling:
//   specific force   int32 Q20 m/s^2   clamped to +-256 m/s^2 (26 g; the MPU9250 clips at 16 g)
//   angular rate     int32 Q24 rad/s   clamped to +-64 rad/s  (the MPU9250 clips at 34.9 rad/s)
//   dt               uint32 microseconds
//   angles           int32 binary angle (BAM): 2^32 = one turn, so [-2^31, 2^31) = [-pi, pi);
//                    differences are taken modulo one turn, which *is* wrap_pi (the one place
//                    where modular arithmetic is intended)
//   field magnitude  int32 Q16 uT      clamped to [0, 32767] uT (also the array's magnetometer
//                                      spread of the optional gradient term)
//   statistics       uint64 Q16 (T * 65536), saturating at UINT64_MAX
//   thresholds       log2 domain int64 Q32 for the adaptive SHOE threshold (exact exponential
//                    decay, power law as a product), linear uint64 Q16 otherwise
// Every conversion from a real number saturates (NaN -> 0); every sum of squares is a
// saturating uint64 add; every product by a configured weight goes through a 96-bit
// multiply-shift that saturates. Nothing wraps except the binary angles.
#pragma once

#include <cstdint>

#include "insole/nav/config.hpp"

namespace insole::nav::fx {

// ---- primitives -----------------------------------------------------------------------------

constexpr std::uint64_t kU64Max = ~std::uint64_t{0};

// Real -> integer, rounded to nearest, clamped to [lo, hi]; NaN -> 0.
inline std::int64_t to_int_sat(double x, std::int64_t lo, std::int64_t hi) {
    if (!(x == x)) return 0;
    if (x >= static_cast<double>(hi)) return hi;
    if (x <= static_cast<double>(lo)) return lo;
    return static_cast<std::int64_t>(x >= 0.0 ? x + 0.5 : x - 0.5);
}

inline std::uint64_t add_sat(std::uint64_t a, std::uint64_t b) { return a > kU64Max - b ? kU64Max : a + b; }

inline std::uint64_t sq(std::int64_t v) {
    const std::uint64_t a = v < 0 ? static_cast<std::uint64_t>(-(v + 1)) + 1u : static_cast<std::uint64_t>(v);
    if (a >= (std::uint64_t{1} << 32)) return kU64Max;
    return a * a;
}

inline std::int32_t to_signed(std::uint32_t u) {
    return u < 0x80000000u ? static_cast<std::int32_t>(u) : -static_cast<std::int32_t>(~u) - 1;
}

inline int clz64(std::uint64_t x) { return x == 0 ? 64 : __builtin_clzll(x); }

// A positive real constant c as m * 2^-s with m in [2^31, 2^32): products x*c are formed exactly
// to 96 bits and shifted once.
struct Scale {
    std::uint32_t m = 0;
    int s = 0;
};

inline Scale make_scale(double c) {
    Scale r;
    if (!(c > 0.0)) return r;  // zero (and NaN): multiplies to 0
    int s = 0;
    while (c >= 4294967296.0 && s > -64) { c *= 0.5; --s; }
    while (c < 2147483648.0 && s < 160) { c *= 2.0; ++s; }
    const double m = c + 0.5;
    r.m = m >= 4294967295.0 ? 0xffffffffu : static_cast<std::uint32_t>(m);
    r.s = s;
    return r;
}

// floor(x * k.m * 2^-k.s), saturating.
inline std::uint64_t mul_scale(std::uint64_t x, Scale k) {
    if (k.m == 0 || x == 0) return 0;
    const std::uint64_t hi = (x >> 32) * k.m;                 // weight 2^32
    const std::uint64_t lo = (x & 0xffffffffu) * k.m;         // weight 1
    const std::uint64_t top = hi + (lo >> 32);                // product >> 32 (no overflow)
    const std::uint64_t low = lo & 0xffffffffu;
    if (k.s >= 96) return 0;
    if (k.s >= 32) return top >> (k.s - 32);
    if (k.s < 0) {  // a weight >= 2^32: shift left with saturation
        const std::uint64_t r = mul_scale(x, Scale{k.m, 0});
        const int l = -k.s;
        return l >= 64 || r > (kU64Max >> l) ? kU64Max : r << l;
    }
    const int up = 32 - k.s;  // 1..32
    if ((top >> (64 - up)) != 0) return kU64Max;
    return (top << up) | (low >> k.s);
}

// log2(x) in Q32 for x > 0 (24 fraction bits exact to the last, by repeated squaring);
// x == 0 gives kLogZero.
constexpr std::int64_t kLogZero = -(std::int64_t{1} << 62);
inline std::int64_t log2_q32(std::uint64_t x) {
    if (x == 0) return kLogZero;
    const int n = 63 - clz64(x);
    std::uint64_t m = n >= 31 ? x >> (n - 31) : x << (31 - n);  // Q31 in [1, 2)
    std::int64_t frac = 0;
    for (int i = 0; i < 24; ++i) {
        m = (m * m) >> 31;
        frac <<= 1;
        if (m >= (std::uint64_t{1} << 32)) {
            frac |= 1;
            m >>= 1;
        }
    }
    return (static_cast<std::int64_t>(n) << 32) + (frac << 8);
}

// log2 of a positive real, Q32 (configuration time only).
inline std::int64_t log2_q32(double v) {
    if (!(v > 0.0)) return kLogZero;
    int e = 0;
    while (v >= 4611686018427387904.0) { v *= 0.5; ++e; }   // < 2^62
    while (v < 1099511627776.0) { v *= 2.0; --e; }            // >= 2^40
    return log2_q32(static_cast<std::uint64_t>(v)) + static_cast<std::int64_t>(e) * (std::int64_t{1} << 32);
}

inline std::uint64_t isqrt64(std::uint64_t x) {
    std::uint64_t r = 0, bit = std::uint64_t{1} << 62;
    while (bit > x) bit >>= 2;
    while (bit != 0) {
        if (x >= r + bit) {
            x -= r + bit;
            r = (r >> 1) + bit;
        } else {
            r >>= 1;
        }
        bit >>= 2;
    }
    return r;
}

// ---- conversions from SI ----------------------------------------------------------------------

constexpr int kAccelQ = 20;
constexpr int kGyroQ = 24;
constexpr int kMagQ = 16;
constexpr int kStatQ = 16;
constexpr double kAccelMax = 256.0;   // m/s^2
constexpr double kGyroMax = 64.0;     // rad/s
constexpr double kMagMax = 32767.0;   // uT
constexpr double kTwoPi = 6.283185307179586476925;

inline std::int32_t accel_q(double a) {
    const std::int64_t lim = static_cast<std::int64_t>(kAccelMax * (1 << kAccelQ));
    return static_cast<std::int32_t>(to_int_sat(a * (1 << kAccelQ), -lim, lim));
}
inline std::int32_t gyro_q(double w) {
    const std::int64_t lim = static_cast<std::int64_t>(kGyroMax * (1 << kGyroQ));
    return static_cast<std::int32_t>(to_int_sat(w * (1 << kGyroQ), -lim, lim));
}
inline std::int32_t mag_q(double ut) {
    return static_cast<std::int32_t>(to_int_sat(ut * (1 << kMagQ), 0, static_cast<std::int64_t>(kMagMax * (1 << kMagQ))));
}
// Radians (any finite value) -> binary angle; NaN -> 0.
inline std::int32_t angle_bam(double rad) {
    if (!(rad == rad) || rad > 1e15 || rad < -1e15) return 0;
    const double turns = rad / kTwoPi;
    const double frac = turns - static_cast<double>(static_cast<std::int64_t>(turns));  // (-1, 1)
    const std::int64_t v = to_int_sat(frac * 4294967296.0, -(std::int64_t{1} << 33), std::int64_t{1} << 33);
    return to_signed(static_cast<std::uint32_t>(static_cast<std::uint64_t>(v) & 0xffffffffu));
}
inline std::int32_t angle_diff(std::int32_t a, std::int32_t b) {  // wrap_pi(a - b)
    return to_signed(static_cast<std::uint32_t>(a) - static_cast<std::uint32_t>(b));
}
inline double stat_to_double(std::uint64_t q16) { return static_cast<double>(q16) / 65536.0; }

// ---- SHOE -------------------------------------------------------------------------------------

class ShoeDetectorFx {
public:
    static constexpr int kMaxWindow = 31;

    // Same window rule as ShoeDetector (shoe_window_samples).
    void configure(const ShoeConfig& cfg, double rate_hz, double gravity) {
        adaptive_ = cfg.adaptive;
        window_ = shoe_window_samples(cfg.window_s, rate_hz, kMaxWindow);
        g_q_ = to_int_sat(gravity * (1 << kAccelQ), 0, std::int64_t{1} << 30);
        const double wd = static_cast<double>(window_);
        // T = sa / (sigma_a^2 W) + sw / (sigma_w^2 W); sa in Q40 (m/s^2)^2, sw in Q48 (rad/s)^2.
        k_a_ = make_scale(1.0 / (cfg.sigma_a_m_s2 * cfg.sigma_a_m_s2 * wd) * 65536.0 / 1099511627776.0);
        k_w_ = make_scale(1.0 / (cfg.sigma_w_rad_s * cfg.sigma_w_rad_s * wd) * 65536.0 / 281474976710656.0);
        gamma_q_ = static_cast<std::uint64_t>(to_int_sat(cfg.gamma * 65536.0, 0, INT64_MAX));
        // Adaptive threshold in log2 (Q32): L_th = log2 gamma - k log2 ref + k log2 swing.
        exponent_q16_ = to_int_sat(cfg.exponent * 65536.0, -(std::int64_t{1} << 24), std::int64_t{1} << 24);
        l_gamma_over_ref_ = log2_q32(cfg.gamma) - mul_q16(log2_q32(cfg.swing_ref), exponent_q16_);
        l_gmin_ = log2_q32(cfg.gamma_min);
        l_gmax_ = log2_q32(cfg.gamma_max);
        l_ref_ = log2_q32(cfg.swing_ref);
        l_gamma_ = log2_q32(cfg.gamma);
        // Stride floor (ShoeDetector): log2 of floor_factor and of valley_ratio, Q32.
        floor_on_ = cfg.floor_factor > 0.0 && cfg.valley_ratio > 0.0;
        l_kappa_ = floor_on_ ? log2_q32(cfg.floor_factor) : 0;
        l_ratio_ = floor_on_ ? log2_q32(cfg.valley_ratio) : 0;
        // Decay of the swing level: log2 falls by dt / (tau ln 2); per microsecond in Q48.
        const double per_us = 1.0 / (cfg.swing_decay_s * 1e6 * 0.69314718055994530942);
        decay_q48_per_us_ = static_cast<std::uint64_t>(to_int_sat(per_us * 281474976710656.0, 0, INT64_MAX));
        reset();
    }

    void reset() {
        count_ = 0;
        head_ = 0;
        stat_ = 0;
        l_swing_ = l_ref_;
        l_th_ = l_gamma_;
        l_pl_ = l_gamma_;
        floor_only_ = false;
        in_valley_ = false;
        valley_missed_ = false;
        l_vmin_ = 0;
        l_floor_ = kLogFloor;
    }

    // One sample (accel Q20, gyro Q24, dt in us); the stance decision for the window ending at it.
    bool update(const std::int32_t f[3], const std::int32_t w[3], std::uint32_t dt_us) {
        for (int i = 0; i < 3; ++i) f_[head_][i] = f[i];
        w2_[head_] = add_sat(add_sat(sq(w[0]), sq(w[1])), sq(w[2]));  // Q48
        head_ = (head_ + 1) % window_;
        if (count_ < window_) ++count_;
        if (count_ < window_) return false;

        std::int64_t s[3] = {0, 0, 0};
        for (int k = 0; k < window_; ++k)
            for (int i = 0; i < 3; ++i) s[i] += f_[k][i];
        // Direction of the mean: s >> 4 keeps |s|^2 inside 64 bits for any clamped input.
        std::int64_t sn[3];
        std::uint64_t n2 = 0;
        for (int i = 0; i < 3; ++i) {
            sn[i] = s[i] / 16;
            n2 = add_sat(n2, sq(sn[i]));
        }
        const std::int64_t n = static_cast<std::int64_t>(isqrt64(n2));
        std::int64_t up[3] = {0, 0, 0};
        if (n > 0) {
            const std::int64_t k = (g_q_ << 24) / n;  // g / |s|, Q24
            for (int i = 0; i < 3; ++i) up[i] = (sn[i] * k) / (std::int64_t{1} << 24);
        }
        std::uint64_t sa = 0, sw = 0;  // Q40, Q48
        for (int k = 0; k < window_; ++k) {
            for (int i = 0; i < 3; ++i) sa = add_sat(sa, sq(static_cast<std::int64_t>(f_[k][i]) - up[i]));
            sw = add_sat(sw, w2_[k]);
        }
        stat_ = add_sat(mul_scale(sa, k_a_), mul_scale(sw, k_w_));
        if (!adaptive_) return stat_ < gamma_q_;  // no stride floor: floor_only_ stays false
        // Swing level: peak hold of T with exact exponential decay in the log domain.
        const std::int64_t l_stat = log2_q32(stat_) - (std::int64_t{kStatQ} << 32);
        const std::int64_t decayed = l_swing_ - static_cast<std::int64_t>((decay_q48_per_us_ * dt_us) >> 16);
        l_swing_ = l_stat > decayed ? l_stat : decayed;
        if (l_swing_ < kLogFloor) l_swing_ = kLogFloor;  // keeps the power-law product in range
        std::int64_t lt = l_gamma_over_ref_ + mul_q16(l_swing_, exponent_q16_);
        l_pl_ = lt < l_gmin_ ? l_gmin_ : (lt > l_gmax_ ? l_gmax_ : lt);
        if (floor_on_) {
            const std::int64_t gate = l_swing_ - l_ratio_;
            if (l_stat < gate) {
                if (!in_valley_ || l_stat < l_vmin_) {
                    l_vmin_ = l_stat;
                    valley_missed_ = l_stat >= (lt < l_gmin_ ? l_gmin_ : lt);
                }
                in_valley_ = true;
            } else if (in_valley_) {
                in_valley_ = false;
                l_floor_ = valley_missed_ ? l_vmin_ : kLogFloor;
            }
            std::int64_t fl = l_floor_ + l_kappa_;
            if (fl > gate) fl = gate;
            if (fl > lt) lt = fl;
        }
        if (lt < l_gmin_) lt = l_gmin_;
        if (lt > l_gmax_) lt = l_gmax_;
        l_th_ = lt;
        const bool stance = l_stat < l_th_;
        floor_only_ = stance && !(l_stat < l_pl_);
        return stance;
    }

    std::uint64_t statistic_q16() const { return stat_; }
    // log2 of the threshold in Q32 (adaptive), or gamma's when the threshold is fixed.
    std::int64_t log2_threshold_q32() const { return adaptive_ ? l_th_ : l_gamma_; }
    // The same without the stride floor (ShoeDetector::power_law_threshold), and whether the last
    // sample was a stance only because the floor raised the threshold (ShoeDetector::floor_only).
    std::int64_t log2_power_law_threshold_q32() const { return adaptive_ ? l_pl_ : l_gamma_; }
    bool floor_only() const { return floor_only_; }
    double statistic() const { return stat_to_double(stat_); }
    int window() const { return window_; }

private:
    // (a * b) >> 16 for a Q32 log value and a Q16 exponent; |a| < 2^40, |b| < 2^24.
    static constexpr std::int64_t kLogFloor = -(std::int64_t{256} << 32);  // 2^-256
    static std::int64_t mul_q16(std::int64_t a, std::int64_t b) {
        const std::int64_t p = a * b;
        return p >= 0 ? p >> 16 : -((-p) >> 16);
    }

    std::int32_t f_[kMaxWindow][3] = {};
    std::uint64_t w2_[kMaxWindow] = {};
    int window_ = 3, count_ = 0, head_ = 0;
    bool adaptive_ = true;
    std::int64_t g_q_ = 0;
    Scale k_a_{}, k_w_{};
    std::uint64_t gamma_q_ = 0, stat_ = 0;
    std::int64_t exponent_q16_ = 0, l_gamma_over_ref_ = 0, l_gmin_ = 0, l_gmax_ = 0, l_ref_ = 0, l_gamma_ = 0;
    std::int64_t l_swing_ = 0, l_th_ = 0, l_pl_ = 0;  // l_pl_: the power law's alone
    bool floor_only_ = false;
    std::uint64_t decay_q48_per_us_ = 0;
    bool floor_on_ = false, in_valley_ = false, valley_missed_ = false;
    std::int64_t l_kappa_ = 0, l_ratio_ = 0, l_vmin_ = 0, l_floor_ = 0;  // stride floor, log2 Q32
};

// ---- QSF / iQSF / proposed GLRT -----------------------------------------------------------------

struct QsfDecisionFx {
    bool ready = false, qsf = false, iqsf = false, proposed = false;
    std::uint64_t glrt_q16 = 0;       // T, with the gradient term when MagConfig::gradient_term
    std::uint64_t glrt_grad_q16 = 0;  // the gradient term alone, computed even when disabled
};

class QsfDetectorFx {
public:
    static constexpr std::uint32_t kMaxWindow = 16;

    void configure(const MagConfig& c) {
        w_ = c.window_steps < 1 ? 1u : (c.window_steps > kMaxWindow ? kMaxWindow : c.window_steps);
        const double wd = static_cast<double>(w_);
        const double rad_per_bam = kTwoPi / 4294967296.0;
        const double q = 65536.0;  // T in Q16
        k_psi_ = make_scale(rad_per_bam * rad_per_bam / (c.sigma_psi_rad * c.sigma_psi_rad) / wd * q);
        k_incl_ = make_scale(rad_per_bam * rad_per_bam / (c.sigma_incl_rad * c.sigma_incl_rad) / wd * q);
        k_mag_ = make_scale(1.0 / (q * q) / (c.sigma_mag_ut * c.sigma_mag_ut) / wd * q);
        k_grad_ = make_scale(1.0 / (q * q) / (c.sigma_grad_ut * c.sigma_grad_ut) / wd * q);
        grad_on_ = c.gradient_term;
        gamma_q_ = static_cast<std::uint64_t>(to_int_sat(c.gamma * q, 0, INT64_MAX));
        qsf_mag_ = to_int_sat(c.qsf_mag_rate_ut * q, 0, INT64_MAX);
        iqsf_mag_ = to_int_sat(c.iqsf_mag_rate_ut * q, 0, INT64_MAX);
        iqsf_psi_ = to_int_sat(c.iqsf_heading_rate_rad / rad_per_bam, 0, INT64_MAX);
        iqsf_gyro_ = to_int_sat(c.iqsf_gyro_rate_rad / rad_per_bam, 0, INT64_MAX);
        reset();
    }
    void reset() {
        n_ = 0;
        head_ = 0;
    }
    std::uint32_t window() const { return w_; }

    // One valid stance: binary angles psi_mag, psi_g, incl; |m| and the array's magnetometer
    // spread in Q16 uT (spread_valid false when the stance has none), as QsfDetector::push.
    QsfDecisionFx push(std::int32_t psi_mag, std::int32_t psi_g, std::int32_t incl, std::int32_t mag,
                       std::int32_t spread = 0, bool spread_valid = false) {
        Step& s = ring_[head_];
        s.psi_mag = psi_mag;
        s.psi_g = psi_g;
        s.incl = incl;
        s.mag = mag;
        s.spread = spread;
        s.spread_valid = spread_valid;
        head_ = (head_ + 1u) % kRing;
        if (n_ < kRing) ++n_;
        QsfDecisionFx d;
        if (n_ < w_ + 1u) return d;
        d.ready = true;
        bool qsf = true, iqsf = true;
        std::uint64_t t = 0, tg = 0;
        for (std::uint32_t k = 0; k < w_; ++k) {
            const Step& cur = at(k);
            const Step& prev = at(k + 1u);
            const std::int64_t dmag = static_cast<std::int64_t>(cur.mag) - prev.mag;
            const std::int64_t dincl = static_cast<std::int64_t>(cur.incl) - prev.incl;  // |I| <= pi/2: no wrap
            const std::int64_t dpsi_mag = angle_diff(cur.psi_mag, prev.psi_mag);
            const std::int64_t dpsi_g = angle_diff(cur.psi_g, prev.psi_g);
            const std::int64_t dk = angle_diff(angle_diff(cur.psi_mag, cur.psi_g), angle_diff(prev.psi_mag, prev.psi_g));
            t = add_sat(t, mul_scale(sq(dk), k_psi_));
            t = add_sat(t, mul_scale(sq(dincl), k_incl_));
            t = add_sat(t, mul_scale(sq(dmag), k_mag_));
            if (cur.spread_valid && prev.spread_valid) {
                const std::int64_t g = static_cast<std::int64_t>(cur.spread) - prev.spread;
                tg = add_sat(tg, mul_scale(sq(g), k_grad_));
            }
            if (!(abs64(dmag) < qsf_mag_)) qsf = false;
            if (!(abs64(dmag) < iqsf_mag_ && abs64(dpsi_mag) < iqsf_psi_ && abs64(dpsi_g) < iqsf_gyro_)) iqsf = false;
        }
        if (grad_on_) t = add_sat(t, tg);
        d.glrt_grad_q16 = tg;
        d.glrt_q16 = t;
        d.qsf = qsf;
        d.iqsf = iqsf;
        d.proposed = t < gamma_q_;
        return d;
    }

private:
    struct Step {
        std::int32_t psi_mag, psi_g, incl, mag, spread;
        bool spread_valid;
    };
    static std::int64_t abs64(std::int64_t v) { return v < 0 ? -v : v; }
    static constexpr std::uint32_t kRing = kMaxWindow + 1u;
    const Step& at(std::uint32_t back) const { return ring_[(head_ + kRing - 1u - back) % kRing]; }

    Step ring_[kRing] = {};
    std::uint32_t n_ = 0, head_ = 0, w_ = 3;
    Scale k_psi_{}, k_incl_{}, k_mag_{}, k_grad_{};
    bool grad_on_ = false;
    std::uint64_t gamma_q_ = 0;
    std::int64_t qsf_mag_ = 0, iqsf_mag_ = 0, iqsf_psi_ = 0, iqsf_gyro_ = 0;
};

}  // namespace insole::nav::fx
