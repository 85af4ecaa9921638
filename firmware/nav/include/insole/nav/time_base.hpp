// The navigator's time base: the interval each sample is integrated over, from the timestamps.
// A timestamp that does not increase is dropped; an interval above NavConfig::max_dt_s is a gap
// (lost frames and a jump of the clock cannot be told apart here): the sample covers one nominal
// interval and the covariance alone grows over the rest. Integrating one sample's rate over the
// whole gap would turn a swing's 400 deg/s into tens of degrees of attitude error.
#pragma once

#include <cstdint>

#include "insole/nav/types.hpp"

namespace insole::nav {

template <typename S> struct SampleInterval {
    S dt = S(0);     // integrate the sample over this
    S gap_s = S(0);  // time beyond one nominal interval that no sample covers (0: none)
};

template <typename S> class TimeBase {
public:
    void configure(double rate_hz, double max_dt_s) {
        nominal_dt_ = S(1.0 / rate_hz);
        max_dt_s_ = max_dt_s;
    }

    // The interval of the sample at t_us; false (and counted) when t_us does not increase, and
    // then nothing changes.
    bool advance(std::int64_t t_us, HealthCounters& h, SampleInterval<S>& iv) {
        iv.dt = nominal_dt_;
        iv.gap_s = S(0);
        if (!have_prev_) {
            first_t_us_ = t_us;
            have_prev_ = true;
            prev_t_us_ = t_us;
            return true;
        }
        if (t_us <= prev_t_us_) {
            ++h.time_reversals;
            return false;
        }
        const std::int64_t dt_us = static_cast<std::int64_t>(static_cast<std::uint64_t>(t_us) - static_cast<std::uint64_t>(prev_t_us_));
        if (dt_us != cache_us_) {
            const double dt_s = static_cast<double>(static_cast<std::uint64_t>(dt_us)) * 1e-6;
            cache_us_ = dt_us;
            cache_gap_ = dt_s > max_dt_s_;
            cache_ = cache_gap_ ? S(dt_s) - nominal_dt_ : S(dt_s);
        }
        if (cache_gap_) {
            ++h.time_gaps;
            iv.gap_s = cache_;
        } else {
            iv.dt = cache_;
        }
        prev_t_us_ = t_us;
        return true;
    }

    // Seconds from the first sample to t_us.
    double since_first_s(std::int64_t t_us) const {
        return static_cast<double>(static_cast<std::uint64_t>(t_us) - static_cast<std::uint64_t>(first_t_us_)) * 1e-6;
    }

    S nominal_dt() const { return nominal_dt_; }
    std::int64_t last_us() const { return prev_t_us_; }  // the last accepted sample's time

private:
    S nominal_dt_ = S(0);
    double max_dt_s_ = 0.0;
    bool have_prev_ = false;
    std::int64_t prev_t_us_ = 0, first_t_us_ = 0;
    // The last interval and what advance() made of it: the same interval (the nominal one, nearly
    // always) skips the double arithmetic, a library call per sample on the Cortex-M4F. Same
    // values as computing it again.
    std::int64_t cache_us_ = -1;
    S cache_ = S(0);
    bool cache_gap_ = false;
};

}  // namespace insole::nav
