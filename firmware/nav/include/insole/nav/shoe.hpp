// SHOE zero-velocity detector (Skog et al. 2010; docs/algorithms.md#shoe), causal window, with a
// gait-adaptive threshold.
//
//   T = (1/W) sum_k [ |f_k - g mean(f)/|mean(f)||^2 / sigma_a^2 + |w_k|^2 / sigma_w^2 ]
//
// The window ends at the newest sample, so a stance is declared W-1 samples after the foot
// stops and released on the first moving sample: late onset, prompt release, never a ZUPT
// on a moving foot.
#pragma once

#include <cmath>

#include "insole/nav/config.hpp"
#include "insole/nav/detmath.hpp"
#include "insole/nav/types.hpp"

namespace insole::nav {

template <typename S> class ShoeDetector {
public:
    static constexpr int kMaxWindow = 31;

    void configure(const ShoeConfig& cfg, double rate_hz, S gravity) {
        cfg_ = cfg;
        window_ = shoe_window_samples(cfg.window_s, rate_hz, kMaxWindow);
        g_ = gravity;
        inv_var_a_ = S(1.0 / (cfg.sigma_a_m_s2 * cfg.sigma_a_m_s2));
        inv_var_w_ = S(1.0 / (cfg.sigma_w_rad_s * cfg.sigma_w_rad_s));
        decay_per_s_ = S(1.0 / cfg.swing_decay_s);
        decay_dt_ = S(-1);  // recompute the cached decay factor
        log_gamma_over_ref_ = S(detmath::log(cfg.gamma) - cfg.exponent * detmath::log(cfg.swing_ref));
        // The configuration's doubles in S once: a double -> float conversion per sample is a
        // library call on the Cortex-M4F (no double FPU).
        gamma_ = S(cfg.gamma);
        exponent_ = S(cfg.exponent);
        gamma_min_ = S(cfg.gamma_min);
        gamma_max_ = S(cfg.gamma_max);
        floor_factor_ = S(cfg.floor_factor);
        inv_valley_ratio_ = cfg.valley_ratio > 0 ? S(1.0 / cfg.valley_ratio) : S(0);
        min_run_ = min_stance_samples(cfg.min_stance_s, rate_hz);
        reset();
    }

    void reset() {
        count_ = 0;
        head_ = 0;
        stat_ = S(0);
        newest_ = S(0);
        swing_level_ = S(cfg_.swing_ref);
        stance_ = false;
        threshold_ = gamma_;
        power_law_ = gamma_;
        in_valley_ = false;
        valley_missed_ = false;
        valley_min_ = S(0);
        floor_ = S(0);
        run_ = 0;
    }

    // The samples a still run needs before it is a stance: ceil(min_stance_s x rate), 0 when off.
    static int min_stance_samples(double min_stance_s, double rate_hz) {
        if (!(min_stance_s > 0.0) || !(rate_hz > 0.0)) return 0;
        const double n = std::ceil(min_stance_s * rate_hz - 1e-6);  // 0.02 s x 100 Hz is 2, not 3
        return n < 1.0 ? 1 : (n > 1.0e6 ? 1000000 : static_cast<int>(n));
    }

    // Push one sample; returns the stance decision for the window ending at it.
    bool update(const Vec3<S>& f, const Vec3<S>& w, S dt) {
        f_[head_] = f;
        w2_[head_] = w.squaredNorm();
        head_ = (head_ + 1) % window_;
        if (count_ < window_) ++count_;
        if (count_ < window_) return false;

        Vec3<S> mean = Vec3<S>::Zero();
        for (int i = 0; i < window_; ++i) mean += f_[i];
        const S n = mean.norm();
        const Vec3<S> up = n > S(0) ? Vec3<S>(mean * (g_ / n)) : Vec3<S>(Vec3<S>::Zero());
        S sa = S(0), sw = S(0);
        for (int i = 0; i < window_; ++i) {
            sa += (f_[i] - up).squaredNorm();
            sw += w2_[i];
        }
        stat_ = (sa * inv_var_a_ + sw * inv_var_w_) / S(window_);
        newest_ = (f - up).squaredNorm() * inv_var_a_ + w2_[(head_ + window_ - 1) % window_] * inv_var_w_;
        adapt(dt);
        // Minimum stance duration: the length of the current still run, saturating at min_run_.
        if (!(stat_ < threshold_)) {
            run_ = 0;
            stance_ = false;
            return false;
        }
        if (run_ < min_run_) ++run_;
        stance_ = run_ >= min_run_;
        return stance_;
    }

    S statistic() const { return stat_; }
    // The newest sample's own term of T (same reference `up`). At the release of a stance the
    // window mean lags the foot by up to half a window: the newest sample already moves while T
    // is still below the threshold (NavConfig::zupt_sigma_newest).
    S newest_statistic() const { return newest_; }
    S threshold() const { return threshold_; }
    // The threshold the power law alone gives (clamped to [gamma_min, gamma_max]); the same as
    // threshold() unless the stride floor raised it.
    S power_law_threshold() const { return power_law_; }
    // The last sample was a stance only because the stride floor raised the threshold: T is at
    // or above the power-law threshold (NavConfig::zupt_floor_sigma_gain weighs its ZUPT).
    bool floor_only() const { return stance_ && !(stat_ < power_law_); }
    S swing_level() const { return swing_level_; }
    S stride_floor() const { return floor_; }
    int window() const { return window_; }
    int min_stance_run() const { return min_run_; }  // samples (0: off)

private:
    // The swing level is a peak-hold of T with exponential decay (time constant swing_decay_s);
    // the threshold scales with it by a power law, clamped to [gamma_min, gamma_max].
    void adapt(S dt) {
        if (!cfg_.adaptive) {
            threshold_ = gamma_;
            power_law_ = gamma_;
            return;
        }
        using detmath::exp;
        using detmath::log;
        if (!(dt == decay_dt_)) {  // dt is the nominal interval nearly always: one exp per change
            decay_dt_ = dt;
            decay_ = exp(-dt * decay_per_s_);
        }
        const S decayed = swing_level_ * decay_;
        swing_level_ = stat_ > decayed ? stat_ : decayed;
        const S lg = log_gamma_over_ref_ + exponent_ * log(swing_level_);
        S th = exp(lg);
        power_law_ = th < gamma_min_ ? gamma_min_ : (th > gamma_max_ ? gamma_max_ : th);
        if (floor_factor_ > S(0)) {
            // Stride floor: the minimum of T over the last valley (a run below the gate), kept
            // only when the power law missed it (the valley's stillest sample was above the
            // power-law threshold there), times floor_factor, capped at the gate. Updated when
            // the valley ends (the next swing); a valley the power law found clears it.
            const S gate = swing_level_ * inv_valley_ratio_;
            if (stat_ < gate) {
                if (!in_valley_ || stat_ < valley_min_) {
                    valley_min_ = stat_;
                    valley_missed_ = stat_ >= (th < gamma_min_ ? gamma_min_ : th);
                }
                in_valley_ = true;
            } else if (in_valley_) {
                in_valley_ = false;
                floor_ = valley_missed_ ? valley_min_ : S(0);
            }
            S fl = floor_ * floor_factor_;
            if (fl > gate) fl = gate;
            if (fl > th) th = fl;
        }
        if (th < gamma_min_) th = gamma_min_;
        if (th > gamma_max_) th = gamma_max_;
        threshold_ = th;
    }

    ShoeConfig cfg_{};
    Vec3<S> f_[kMaxWindow];
    S w2_[kMaxWindow] = {};
    int window_ = 3;
    int count_ = 0;
    int head_ = 0;
    S g_ = S(9.80665);
    S inv_var_a_ = S(1), inv_var_w_ = S(1);
    S decay_per_s_ = S(1);
    S decay_dt_ = S(-1), decay_ = S(1);  // exp(-decay_dt_ decay_per_s_), cached
    S log_gamma_over_ref_ = S(0);  // log(gamma) - exponent log(swing_ref)
    S gamma_ = S(0), exponent_ = S(0), gamma_min_ = S(0), gamma_max_ = S(0);  // cfg_ in S
    S floor_factor_ = S(0), inv_valley_ratio_ = S(0);
    bool in_valley_ = false, valley_missed_ = false;
    S valley_min_ = S(0);  // minimum of T in the current valley
    S floor_ = S(0);       // minimum of T in the last completed valley (0: none yet)
    int min_run_ = 0;  // ShoeConfig::min_stance_s in samples
    int run_ = 0;      // still decisions in a row, up to min_run_
    S stat_ = S(0);
    S newest_ = S(0);
    S swing_level_ = S(1);
    S threshold_ = S(1);
    S power_law_ = S(1);  // the threshold without the stride floor
    bool stance_ = false;  // the last decision
};

}  // namespace insole::nav
