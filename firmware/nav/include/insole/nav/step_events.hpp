// Step events (StepEvent): a step ends when a stance begins after a swing of at least
// NavConfig::step_min_swing_s. Each carries the displacement and heading change since the
// previous step's stance onset, in NED and in the step-start heading frame, with their covariances.
#pragma once

#include <cmath>
#include <cstdint>

#include "insole/nav/angles.hpp"
#include "insole/nav/config.hpp"
#include "insole/nav/detmath.hpp"
#include "insole/nav/ekf.hpp"
#include "insole/nav/strapdown.hpp"
#include "insole/nav/types.hpp"

namespace insole::nav {

template <typename S> class StepTracker {
public:
    void configure(const NavConfig& cfg, double rate_hz) {
        const double swing = std::ceil(cfg.step_min_swing_s * rate_hz);
        min_swing_samples_ = swing < 1.0 ? 1u : static_cast<std::uint32_t>(swing);
    }

    // Navigation starts: the first step starts here.
    void start(const Vec3<S>& p, S yaw) {
        last_stance_pos_ = p;
        last_stance_yaw_ = yaw;
    }

    // Whether update() with these flags will close a step (the height aid runs just before it).
    bool closes(bool stance, bool prev_stance) const {
        return stance && !prev_stance && swing_run_ >= min_swing_samples_;
    }
    const Vec3<S>& last_stance_pos() const { return last_stance_pos_; }
    std::uint32_t swing_run() const { return swing_run_; }  // navigating samples since the last stance

    // Every navigating sample, after its updates. True, with `out` filled and the filter's step
    // snapshot taken again, when this sample closes a step.
    template <CovariancePredict Pol>
    bool update(bool stance, bool prev_stance, std::int64_t t_us, const NominalState<S>& x,
                ErrorStateEkf<S, Pol>& ekf, StepEvent<S>& out) {
        const bool closes = this->closes(stance, prev_stance);
        swing_run_ = stance ? 0u : swing_run_ + 1u;
        if (!closes) return false;
        const S yaw = euler_from_dcm(x.C).z();
        out.index = ++count_;
        out.t_us = t_us;
        out.dp = x.p - last_stance_pos_;
        out.dyaw = wrap_pi(yaw - last_stance_yaw_);
        out.yaw0 = last_stance_yaw_;
        const S c0 = detmath::cos(last_stance_yaw_), s0 = detmath::sin(last_stance_yaw_);
        out.dp_step = Vec3<S>(c0 * out.dp.x() + s0 * out.dp.y(), -s0 * out.dp.x() + c0 * out.dp.y(), out.dp.z());
        out.cov = ekf.step_covariance(x.C);
        out.cov_step = ekf.step_frame_covariance(x.C, last_stance_yaw_, out.dp_step);
        ekf.start_step(x.C);
        distance_ += out.dp.template head<2>().norm();
        last_stance_pos_ = x.p;
        last_stance_yaw_ = yaw;
        return true;
    }

    // The navigation frame turned by R (yaw dpsi) about its origin (Navigator::set_heading_from_mag).
    void reframe(const Mat3<S>& R, S dpsi) {
        last_stance_pos_ = R * last_stance_pos_;
        last_stance_yaw_ = wrap_pi(last_stance_yaw_ + dpsi);
    }

    std::uint32_t count() const { return count_; }
    S distance() const { return distance_; }  // horizontal, metres

private:
    std::uint32_t swing_run_ = 0;  // samples since the last stance
    std::uint32_t min_swing_samples_ = 1;
    Vec3<S> last_stance_pos_ = Vec3<S>::Zero();
    S last_stance_yaw_ = S(0);
    std::uint32_t count_ = 0;
    S distance_ = S(0);
};

}  // namespace insole::nav
