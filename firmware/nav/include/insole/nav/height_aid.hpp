// The vertical channel between stances (NavConfig::height, docs/algorithms.md#height-aid):
//   - each step (stance onset to stance onset) is classified from its height change and
//     horizontal run as level, stair or ramp;
//   - a level step's stance height is a pseudo-measurement: it equals the current level's
//     reference height (the first level stance after a climb, or a known floor's height);
//   - stair and ramp steps are counted with their rise;
//   - a vertical specific force while the foot is at rest (a lift) switches the ZUPT's vertical
//     axis off until the cabin stops, and flags the output;
//   - the floor: the index of the level the wearer is on, from the site's storey heights when
//     given, else from the level heights seen so far (clusters) and a nominal storey height.
// Float-friendly, no heap: fixed arrays only.
#pragma once

#include <cmath>
#include <cstdint>

#include "insole/nav/config.hpp"
#include "insole/nav/ekf.hpp"
#include "insole/nav/state_layout.hpp"
#include "insole/nav/strapdown.hpp"
#include "insole/nav/types.hpp"

namespace insole::nav {

// Row of the height measurement on the error state: the estimate's height error is the position
// error's down component, h(x) = p_z, H = e(pos.z) (tests/unit/test_height_aid.cpp checks it
// against finite differences of the injected state).
template <typename S> Eigen::Matrix<S, 1, State::size> height_row() {
    Eigen::Matrix<S, 1, State::size> h = Eigen::Matrix<S, 1, State::size>::Zero();
    h(0, State::pos.idx + 2) = S(1);
    return h;
}

// Classify one step: dz_ned its height change (NED, + = down), run its horizontal length.
inline StepKind classify_step(double dz_ned, double run_m, const HeightConfig& c) {
    const double up = -dz_ned;
    const double a = up < 0.0 ? -up : up;
    const double run = run_m > c.level_min_run_m ? run_m : c.level_min_run_m;
    if (a <= c.level_slope_max * run) return StepKind::Level;
    if (a >= c.stair_min_rise_m && a >= c.stair_min_slope * run_m) return up > 0.0 ? StepKind::StairUp : StepKind::StairDown;
    return up > 0.0 ? StepKind::RampUp : StepKind::RampDown;
}

// The height aid's running totals (HeightAid::summary, Navigator::height_summary).
template <typename S> struct HeightSummary {
    bool height_observed = true;              // false after a lift ride until a known level is seen
    StepKind last_step_kind = StepKind::Unknown;
    bool level_valid = false;                 // on a level run; level_height is its height
    S level_height = S(0);                    // m above the start (up positive)
    std::uint16_t stairs_up = 0, stairs_down = 0;  // stair steps (strides) counted
    S climbed_m = S(0), descended_m = S(0);   // their summed rise, m
    S lift_dz = S(0);                         // NED height change integrated over lift rides, m
};

template <typename S> class HeightAid {
public:
    static constexpr int kMaxLevels = 16;

    void configure(const NavConfig& cfg, double rate_hz) {
        c_ = cfg.height;
        dt_ = S(1.0 / (rate_hz > 0.0 ? rate_hz : 400.0));
        leak_ = S(1) - dt_ / S(3);
        lift_alpha_ = S(1.0 / (1.0 + c_.lift_tau_s * rate_hz));
        // Per-sample thresholds in S: a double compare is a soft-float call on the board's FPU.
        lift_accel_ = S(c_.lift_accel_m_s2);
        lift_stop_ = S(c_.lift_stop_m_s);
        const double settle = std::ceil(c_.lift_settle_s * rate_hz);
        lift_settle_n_ = settle < 1.0 ? 1u : static_cast<std::uint32_t>(settle > 1e7 ? 1e7 : settle);
        const double minst = std::ceil(c_.lift_min_stance_s * rate_hz);
        lift_min_n_ = minst < 0.0 ? 0u : static_cast<std::uint32_t>(minst > 1e9 ? 1e9 : minst);
        const double maxn = std::ceil(c_.lift_max_s * rate_hz);
        lift_max_n_ = maxn < 1.0 ? 1u : static_cast<std::uint32_t>(maxn > 1e9 ? 1e9 : maxn);
        const double fl = std::ceil(kRideFloorEvery_s * rate_hz);
        ride_floor_n_ = fl < 1.0 ? 1u : static_cast<std::uint32_t>(fl > 1e7 ? 1e7 : fl);
    }

    // Navigation starts at height z0 (NED): the start level is floor start_floor.
    void start(S z0) {
        n_levels_ = 0;
        have_ref_ = false;
        start_z_ = z0;
        add_level(z0, S(0));  // the start stance is on a level by definition
        break_run_ = S(0);
        ramp_run_ = 0;
        cur_level_ = 0;
        floor_ = static_cast<std::int16_t>(c_.start_floor);
        floor_conf_ = S(1);
        riding_ = false;
        ride_step_ = false;
        ride_end_run_ = 0;
    }

    bool riding() const { return riding_; }
    std::int16_t floor() const { return floor_; }
    S floor_confidence() const { return floor_conf_; }

    // One stance sample's vertical specific force (a_n.z of the mechanization plus g, m/s^2,
    // NED). Returns true while a lift ride is on. Before the smoothed force passes the threshold
    // the ZUPT has held the cabin's first speed at zero: the force's leaky integrals over the
    // stance (time constant 3 s, so a bias of 0.01 m/s^2 leaves 3 cm/s) are that speed and
    // displacement, and are given back to the state when the ride starts.
    template <CovariancePredict Pol>
    bool stance_sample(S a_nz, bool onset, ErrorStateEkf<S, Pol>& ekf, NominalState<S>& x, HealthCounters& h) {
        if (!c_.lift_detect) return false;
        if (onset && !riding_) {
            ema_ = S(0);
            vint_ = S(0);
            zint_ = S(0);
            stance_n_ = 0;
        }
        if (stance_n_ < 0xFFFFFFFFu) ++stance_n_;
        ema_ += lift_alpha_ * (a_nz - ema_);
        const S a = ema_ < S(0) ? -ema_ : ema_;
        if (!riding_) {
            vint_ = vint_ * leak_ + a_nz * dt_;
            zint_ = zint_ * leak_ + vint_ * dt_;
            if (stance_n_ >= lift_min_n_ && a > lift_accel_) {
                riding_ = true;
                ride_n_ = 0;
                ride_end_run_ = 0;
                x.v.z() += vint_;
                x.p.z() += zint_;
                // What the ZUPT held back is known only as well as the accelerometer's bias.
                const S sv = S(0.05) + S(0.1) * (vint_ < S(0) ? -vint_ : vint_);
                ekf.P_mutable()(State::vel.idx + 2, State::vel.idx + 2) += sv * sv;
                ride_z0_ = x.p.z() - zint_;
                have_ref_ = false;
                ride_step_ = true;
                ++h.lift_rides;
            }
            return riding_;
        }
        ++ride_n_;
        ++h.lift_samples;
        // The floor follows the cabin (its confidence falls with the height's variance, which
        // the ride's accelerometer integral grows), a few times a second, not every sample.
        if (ride_n_ % ride_floor_n_ == 0) update_floor(x.p.z(), ekf);
        const S vz = x.v.z() < S(0) ? -x.v.z() : x.v.z();
        ride_end_run_ = (a < lift_accel_ * S(0.5) && vz < lift_stop_) ? ride_end_run_ + 1u : 0u;
        if (ride_end_run_ >= lift_settle_n_ || ride_n_ >= lift_max_n_) end_ride(x.p.z());
        return riding_;
    }

    // The foot left the stance (the wearer walks out of the cabin): the ride is over.
    void swing_started(S z) {
        if (riding_) end_ride(z);
    }


    // A step just closed (stance onset): classify it and apply the level constraint. `dz` NED
    // height change since the previous stance onset, `run` its horizontal length.
    template <CovariancePredict Pol>
    StepKind on_step(S dz, S run, ErrorStateEkf<S, Pol>& ekf, NominalState<S>& x, HealthCounters& h) {
        if (riding_ || !c_.aid) {
            last_kind_ = StepKind::Unknown;
            update_floor(x.p.z(), ekf);
            return last_kind_;
        }
        if (ride_step_) {
            // The first step out of a lift: its height change is the ride's, not a stair's or a
            // ramp's; it is not classified, and the next level step begins a new level run.
            ride_step_ = false;
            last_kind_ = StepKind::Unknown;
            break_run_ += run;
            ramp_run_ = 0;
            update_floor(x.p.z(), ekf);
            return last_kind_;
        }
        const StepKind k = classify_step(double(dz), double(run), c_);
        last_kind_ = k;
        break_run_ += run;
        const bool ramp = k == StepKind::RampUp || k == StepKind::RampDown;
        ramp_run_ = ramp ? ramp_run_ + 1u : 0u;
        if (k == StepKind::Level) {
            ++h.height_level_steps;
            if (!have_ref_) begin_level(x.p.z(), ekf);
            break_run_ = S(0);
            level_update(ekf, x, h);
            if (cur_level_ >= 0) note_level_step(cur_level_, x.p.z());
        } else {
            // A ramp step keeps the level run (with no level update) until ramp_confirm_steps
            // of them have come in a row; a stair step ends it at once.
            if (!ramp || ramp_run_ >= c_.ramp_confirm_steps) {
                have_ref_ = false;
                cur_level_ = -1;
            }
            const S a = dz < S(0) ? -dz : dz;
            if (k == StepKind::StairUp || k == StepKind::StairDown) {
                ++h.height_stair_steps;
                if (k == StepKind::StairUp) climbed_ += a; else descended_ += a;
                if (k == StepKind::StairUp) ++stairs_up_; else ++stairs_down_;
            } else {
                ++h.height_ramp_steps;
                ramp_ += a;
            }
        }
        update_floor(x.p.z(), ekf);
        return k;
    }

    void fill(NavOutput<S>& out) const {
        out.floor = floor_;
        out.floor_confidence = floor_conf_;
        out.vertical_motion = riding_;
    }

    // The running totals, read when they are wanted (the end of a replay), not every output.
    HeightSummary<S> summary() const {
        HeightSummary<S> h;
        h.height_observed = !rode_unmatched_;
        h.last_step_kind = last_kind_;
        h.stairs_up = stairs_up_;
        h.stairs_down = stairs_down_;
        h.climbed_m = climbed_;
        h.descended_m = descended_;
        h.level_height = have_ref_ ? -ref_z_ : S(0);
        h.level_valid = have_ref_;
        h.lift_dz = lift_dz_;
        return h;
    }

private:
    void end_ride(S z_now) {
        riding_ = false;
        lift_dz_ += z_now - ride_z0_;
        rode_unmatched_ = true;  // the height is an accelerometer integral until a known level
        have_ref_ = false;
    }

    // The first level step of a level run: its reference is a known level within
    // floor_snap_m and within what the height can have drifted since the last level step:
    // floor_snap_sigmas std (the filter's height variance, the level's own at the time it was
    // found, and the level std of each) plus what level steps may drift over the run since then
    // (level_slope_max per metre: the filter's variance alone is centimetres on real walks whose
    // level steps move by several). Else this stance's own height (a new level). Without the
    // gate a half-storey landing 0.4 m below a loading dock walked before was taken for the dock
    // (docs/notes/height-aid.md).
    template <CovariancePredict Pol> void begin_level(S z, const ErrorStateEkf<S, Pol>& ekf) {
        have_ref_ = true;
        ref_z_ = z;
        ref_var_ = S(0);
        cur_level_ = -1;
        const S var = ekf.P()(State::pos.idx + 2, State::pos.idx + 2);
        const S k2 = S(c_.floor_snap_sigmas * c_.floor_snap_sigmas);
        const S lv = S(c_.level_sigma_m * c_.level_sigma_m);
        const S drift = S(c_.level_slope_max) * break_run_;
        int best = -1;
        S best_d = S(c_.floor_snap_m);
        for (int i = 0; i < n_levels_; ++i) {
            const S d = levels_[i].z > z ? levels_[i].z - z : z - levels_[i].z;
            const bool close = d * d <= k2 * (var + levels_[i].var + S(2) * lv) + drift * drift;
            if (levels_[i].steps >= c_.floor_min_steps && d <= best_d && close) {
                best = i;
                best_d = d;
            }
        }
        if (best >= 0 && c_.floor_snap_m > 0.0) {
            ref_z_ = levels_[best].z;
            cur_level_ = best;
            rode_unmatched_ = false;
        } else {
            cur_level_ = add_level(z, var);
        }
    }

    // Inlined into its one caller (on_step): left to GCC's heuristics, the heel image's size moved
    // by 2.6 KB with unrelated changes elsewhere (a separate 2 620 B function or none), and the
    // image has under 3 KB of its flash target to spare (docs/results.md#m4).
    template <CovariancePredict Pol>
    [[gnu::always_inline]] inline void level_update(ErrorStateEkf<S, Pol>& ekf, NominalState<S>& x, HealthCounters& h) {
        const S r = S(c_.level_sigma_m * c_.level_sigma_m) + ref_var_;
        VecN<S> dx;
        if (ekf.update_scalar(height_row<S>(), ref_z_ - x.p.z(), r, dx) == UpdateStatus::Applied) {
            ErrorStateEkf<S, Pol>::inject(x, dx);
            ++h.height_updates;
        }
    }

    // A new level at height z (NED), known to the filter's height variance var there.
    int add_level(S z, S var) {
        if (n_levels_ >= kMaxLevels) {
            // Full: reuse the level seen on the fewest steps (never the start level).
            int worst = 1;
            for (int i = 2; i < n_levels_; ++i)
                if (levels_[i].steps < levels_[worst].steps) worst = i;
            levels_[worst] = Level{z, 0u, var};
            return worst;
        }
        levels_[n_levels_] = Level{z, 0u, var};
        return n_levels_++;
    }

    void note_level_step(int i, S z) {
        (void)z;
        if (levels_[i].steps < 0xFFFFu) ++levels_[i].steps;
    }

    // The floor index and its confidence for the height z (NED): floor i owns the heights from a
    // quarter of the storey below its level to three quarters above it (a landing half-way up
    // still counts as the floor below, docs/algorithms.md#floor). Levels come from the site's
    // storey heights, else from the start and a nominal storey height, with the measured height
    // of each floor level seen on floor_min_steps level steps replacing its nominal one.
    template <CovariancePredict Pol> void update_floor(S z, const ErrorStateEkf<S, Pol>& ekf) {
        const S h = -(z - start_z_);  // height above the start stance, m
        const S var = ekf.P()(State::pos.idx + 2, State::pos.idx + 2);
        const int n = static_cast<int>(c_.floor_heights_m.count);
        const double* H = c_.floor_heights_m.m;
        int f;
        S lo, hi;  // the chosen floor's interval of heights above the start
        if (n >= 2) {
            const int s0 = static_cast<int>(c_.start_floor);
            const double base = H[s0 < n ? s0 : 0];
            f = 0;
            for (int i = 1; i < n; ++i) {
                const double below = H[i] - 0.25 * (H[i] - H[i - 1]);
                if (double(h) + base >= below) f = i;
            }
            lo = f > 0 ? S(H[f] - 0.25 * (H[f] - H[f - 1]) - base) : S(-1e6);
            hi = f + 1 < n ? S(H[f + 1] - 0.25 * (H[f + 1] - H[f]) - base)
                           : S(1e6);
        } else {
            // The storey height: the nominal one, or the mean of h / k over the floor levels
            // walked that sit near the k-th storey of the nominal grid (k >= 1; a level off the
            // grid, such as a loading dock, is left out). The start level is floor start_floor.
            // Two passes: the second with the first's estimate, so that floors further up,
            // off the nominal grid by more than 0.2 storey, are taken in too.
            S st = S(c_.storey_m);
            for (int pass = 0; pass < 2; ++pass) {
                S sum = S(0);
                int cnt = 0;
                for (int i = 1; i < n_levels_; ++i) {
                    if (levels_[i].steps < c_.floor_min_steps) continue;
                    const S hl = -(levels_[i].z - start_z_);
                    const S u = hl / st;
                    const int k = static_cast<int>(u < S(0) ? u - S(0.5) : u + S(0.5));
                    const S off = u - S(k);
                    if (k == 0 || off > S(0.2) || off < S(-0.2)) continue;
                    sum += hl / S(k);
                    ++cnt;
                }
                if (cnt > 0) st = sum / S(cnt);
            }
            const S ref = S(0);
            const int ref_floor = 0;
            const int k = floor_of_offset(h - ref, st);
            f = ref_floor + k;
            lo = ref + st * (S(k) - S(0.25));
            hi = ref + st * (S(k) + S(0.75));
        }
        using std::sqrt;
        const S sd = sqrt(var + S(c_.level_sigma_m * c_.level_sigma_m));
        // P(lo <= true height < hi) for a Gaussian height of std sd about h.
        const S inv = S(1) / (sd * S(1.41421356));
        const S p = S(0.5) * (std::erf((hi - h) * inv) - std::erf((lo - h) * inv));
        floor_ = static_cast<std::int16_t>(f + (n >= 2 ? 0 : static_cast<int>(c_.start_floor)));
        floor_conf_ = p < S(0) ? S(0) : (p > S(1) ? S(1) : p);
        if (rode_unmatched_ && floor_conf_ > S(0.5)) floor_conf_ = S(0.5);  // after a lift, until a known level
    }

    static int floor_of_offset(S dh, S storey) {
        const S u = dh / storey + S(0.25);
        int k = static_cast<int>(u);
        if (S(k) > u) --k;  // floor for negative u
        return k;
    }

    struct Level {
        S z;                  // NED height of the level's reference stance
        std::uint32_t steps;  // level steps seen on it
        S var;                // the filter's height variance at that stance, m^2
    };

    HeightConfig c_{};
    Level levels_[kMaxLevels] = {};
    int n_levels_ = 0, cur_level_ = -1;
    bool have_ref_ = false;
    S ref_z_ = S(0), ref_var_ = S(0), start_z_ = S(0);
    S break_run_ = S(0);  // horizontal run of the steps since the last level step, m
    std::uint32_t ramp_run_ = 0;  // ramp steps in a row (a level run ends at ramp_confirm_steps)
    std::int16_t floor_ = 0;
    S floor_conf_ = S(1);
    StepKind last_kind_ = StepKind::Unknown;
    std::uint16_t stairs_up_ = 0, stairs_down_ = 0;
    S climbed_ = S(0), descended_ = S(0), ramp_ = S(0);
    // Lift.
    S lift_accel_ = S(0), lift_stop_ = S(0);
    S lift_alpha_ = S(0), ema_ = S(0), ride_z0_ = S(0), lift_dz_ = S(0), vint_ = S(0), zint_ = S(0), dt_ = S(0), leak_ = S(1);
    bool riding_ = false, rode_unmatched_ = false;
    bool ride_step_ = false;  // the step that ends after a ride has the ride's height change
    static constexpr double kRideFloorEvery_s = 0.25;
    std::uint32_t ride_floor_n_ = 100;
    std::uint32_t ride_n_ = 0, ride_end_run_ = 0, lift_settle_n_ = 1, lift_max_n_ = 1, lift_min_n_ = 0, stance_n_ = 0;
};

}  // namespace insole::nav
