// The zero-velocity update (ZUPT) of a stance sample, NavConfig::zupt_sigma_*.
#pragma once

#include "insole/nav/config.hpp"
#include "insole/nav/ekf.hpp"
#include "insole/nav/strapdown.hpp"
#include "insole/nav/types.hpp"

namespace insole::nav {

// The zero-velocity update of a stance sample (NavConfig::zupt_sigma_*): a window that only just
// passed the stance test is weaker evidence of rest than a still one, so the std grows with T/gamma.
// With NavConfig::zupt_sigma_newest, T is the larger of the window's statistic and the newest
// sample's own term (docs/notes/vertical-drift.md). gamma is the power-law threshold; a sample
// that only the stride floor admits is weaker still (NavConfig::zupt_floor_sigma_gain).
template <typename S> class ZeroVelocityUpdate {
public:
    void configure(const NavConfig& cfg) {
        sigma_ = S(cfg.zupt_sigma_m_s);
        gain_ = S(cfg.zupt_sigma_gain);
        floor_gain_ = S(cfg.zupt_floor_sigma_gain);
        newest_ = cfg.zupt_sigma_newest;
    }

    template <CovariancePredict Pol>
    void apply(S statistic, S newest_statistic, S threshold, bool floor_only, ErrorStateEkf<S, Pol>& ekf,
               NominalState<S>& x, HealthCounters& h, bool vertical_free = false) const {
        VecN<S> dx;
        const S t = newest_ && newest_statistic > statistic ? newest_statistic : statistic;
        const S r = t / threshold;
        S sigma = sigma_ * (S(1) + gain_ * r);
        if (floor_only) sigma *= S(1) + floor_gain_ * (r - S(1));
        // A lift ride: the cabin's vertical speed is not zero, so the vertical axis carries
        // (almost) nothing: 1000 m/s (10 m/s would still pull 10 % of a 10 s ride back to zero).
        // One call site (so that the update inlines as before), the vertical std chosen here.
        const UpdateStatus st = ekf.zupt_horizontal(x.v, sigma, vertical_free ? S(1000) : sigma, dx);
        if (st == UpdateStatus::Applied) {
            ErrorStateEkf<S, Pol>::inject(x, dx);
            ++h.zupt_updates;
        }
    }

private:
    S sigma_ = S(0), gain_ = S(0), floor_gain_ = S(0);
    bool newest_ = false;
};

}  // namespace insole::nav
