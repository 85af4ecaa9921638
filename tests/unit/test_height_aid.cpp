// The height aid (insole/nav/height_aid.hpp): its measurement row against finite differences of
// the injected state, the step classes at the gate's edges, the level constraint, the floor index
// and the lift ride's vertical ZUPT switch.
#include <gtest/gtest.h>

#include "insole/nav/height_aid.hpp"

using namespace insole::nav;

namespace {

NominalState<double> sample_state() {
    NominalState<double> x;
    x.C = dcm_from_euler(0.1, -0.2, 0.7);
    x.p = Vec3<double>(3.0, -1.0, -2.5);
    x.v = Vec3<double>(0.2, 0.1, -0.05);
    x.bg = Vec3<double>(0.001, -0.002, 0.0005);
    x.ba = Vec3<double>(0.02, -0.01, 0.03);
    return x;
}

// The measured quantity: the nominal state's height (NED z).
double measure(const NominalState<double>& x) { return x.p.z(); }

}  // namespace

TEST(HeightAid, MeasurementRowMatchesFiniteDifferences) {
    const NominalState<double> x = sample_state();
    const Eigen::Matrix<double, 1, State::size> H = height_row<double>();
    const double eps = 1e-6;
    for (int i = 0; i < State::size; ++i) {
        VecN<double> dx = VecN<double>::Zero();
        dx(i) = eps;
        NominalState<double> y = x;
        ErrorStateEkf<double>::inject(y, dx);
        const double numeric = (measure(y) - measure(x)) / eps;
        EXPECT_NEAR(H(0, i), numeric, 1e-6) << "state " << i;
    }
    // A combined error moves the height by H dx.
    VecN<double> dx;
    for (int i = 0; i < State::size; ++i) dx(i) = 1e-4 * (i + 1) * (i % 2 ? -1.0 : 1.0);
    NominalState<double> y = x;
    ErrorStateEkf<double>::inject(y, dx);
    EXPECT_NEAR(measure(y) - measure(x), (H * dx)(0, 0), 1e-12);
}

TEST(HeightAid, ClassifiesLevelStairsAndTheTwelfthRamp) {
    const HeightConfig c;
    // Level walking with the drift of a step (a few cm at most) at stride lengths 0.5-1.6 m.
    EXPECT_EQ(classify_step(0.015, 1.3, c), StepKind::Level);
    EXPECT_EQ(classify_step(-0.04, 1.3, c), StepKind::Level);
    EXPECT_EQ(classify_step(0.015, 0.1, c), StepKind::Level);  // turning on the spot
    // A 1:12 ramp at any stride is never level (NED: climbing is dz < 0).
    for (double run : {0.4, 0.6, 1.0, 1.3, 1.6}) {
        EXPECT_EQ(classify_step(-run / 12.0, run, c), StepKind::RampUp) << run;
        EXPECT_EQ(classify_step(run / 12.0, run, c), StepKind::RampDown) << run;
    }
    // Stairs: two treads of 0.16 m over 0.6 m, one of 0.15 over 0.3 m.
    EXPECT_EQ(classify_step(-0.32, 0.6, c), StepKind::StairUp);
    EXPECT_EQ(classify_step(0.32, 0.6, c), StepKind::StairDown);
    EXPECT_EQ(classify_step(-0.15, 0.3, c), StepKind::StairUp);
    // A tall step over a long run is a steep ramp, not a stair.
    EXPECT_EQ(classify_step(-0.2, 1.3, c), StepKind::RampUp);
}

namespace {

// Drive the aid through steps of given rise (m, up +) and run; the state's height is moved by
// the rise plus a drift each step, as the INS would between two stances.
struct Walk {
    NavConfig cfg;
    ErrorStateEkf<double> ekf;
    NominalState<double> x;
    HeightAid<double> aid;
    HealthCounters h;
    double step_var = 0.02 * 0.02;  // m^2 of height variance added per step
    explicit Walk(const NavConfig& c) : cfg(c) {
        ekf.init(cfg);
        aid.configure(cfg, 400.0);
        aid.start(x.p.z());
    }
    StepKind step(double rise, double run, double drift) {
        // The INS error grows between stances: the height variance as much as a step's.
        ekf.P_mutable()(State::pos.idx + 2, State::pos.idx + 2) += step_var;
        x.p.z() -= rise;
        x.p.z() += drift;
        x.p.x() += run;
        return aid.on_step(-rise + drift, run, ekf, x, h);
    }
};

}  // namespace

TEST(HeightAid, LevelStepsHoldTheHeightARampIsNotPulledDown) {
    Walk w{NavConfig{}};
    for (int i = 0; i < 200; ++i) EXPECT_EQ(w.step(0.0, 1.3, 0.008), StepKind::Level);  // +8 mm/step sinking
    EXPECT_LT(std::fabs(w.x.p.z()), 0.01) << "200 level steps sinking 8 mm each must stay within 1 cm";
    EXPECT_GT(w.h.height_updates, 190u);
    // 20 strides up a 1:12 ramp of 1.3 m strides: every one a ramp step, the rise kept.
    for (int i = 0; i < 20; ++i) EXPECT_EQ(w.step(1.3 / 12.0, 1.3, 0.0), StepKind::RampUp);
    EXPECT_NEAR(-w.x.p.z(), 20 * 1.3 / 12.0, 0.02);
    // Without the aid the same sinking stays.
    NavConfig off;
    off.height.aid = false;
    Walk v{off};
    for (int i = 0; i < 200; ++i) v.step(0.0, 1.3, 0.008);
    EXPECT_NEAR(v.x.p.z(), 1.6, 1e-9);
}

// The building's first landing (docs/notes/height-aid.md): a 2 m loading dock walked before,
// then a landing half-way up a 3.2 m storey, 0.4 m below the dock. The landing is its own level;
// the dock's height was within floor_snap_m (0.5 m) and used to be taken for it (+0.33 m).
// A level run broken by one misclassified step still comes back to its level.
TEST(HeightAid, ALandingNearAKnownLevelIsNotThatLevel) {
    Walk w{NavConfig{}};
    for (int i = 0; i < 10; ++i) EXPECT_EQ(w.step(0.0, 1.3, 0.0), StepKind::Level);
    for (int i = 0; i < 24; ++i) EXPECT_EQ(w.step(2.0 / 24, 1.0, 0.0), StepKind::RampUp);
    for (int i = 0; i < 10; ++i) EXPECT_EQ(w.step(0.0, 1.3, 0.0), StepKind::Level);  // the dock
    // A dock step taken for a ramp (6 cm on 1.3 m), then level steps 5 cm lower: the same level.
    EXPECT_EQ(w.step(-0.06, 1.3, 0.0), StepKind::RampDown);
    EXPECT_EQ(w.step(0.0, 1.3, 0.01), StepKind::Level);
    EXPECT_NEAR(-w.x.p.z(), 2.0, 0.02) << "a level run broken by one step snaps back to its level";
    for (int i = 0; i < 24; ++i) EXPECT_EQ(w.step(-2.0 / 24, 1.0, 0.0), StepKind::RampDown);
    for (int i = 0; i < 10; ++i) EXPECT_EQ(w.step(0.0, 1.3, 0.0), StepKind::Level);
    EXPECT_NEAR(w.x.p.z(), 0.0, 0.02);
    // Five stair strides of 0.32 m, then the landing's three level steps.
    for (int i = 0; i < 5; ++i) EXPECT_EQ(w.step(0.32, 0.6, 0.0), StepKind::StairUp);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(w.step(0.0, 0.6, 0.0), StepKind::Level);
    EXPECT_NEAR(-w.x.p.z(), 1.6, 0.02) << "the landing must not be taken for the dock 0.4 m above it";
    // With the std gate wide open the old behaviour comes back (the test can fail).
    NavConfig open;
    open.height.floor_snap_sigmas = 1e3;
    Walk v{open};
    for (int i = 0; i < 10; ++i) v.step(0.0, 1.3, 0.0);
    for (int i = 0; i < 24; ++i) v.step(2.0 / 24, 1.0, 0.0);
    for (int i = 0; i < 10; ++i) v.step(0.0, 1.3, 0.0);
    for (int i = 0; i < 24; ++i) v.step(-2.0 / 24, 1.0, 0.0);
    for (int i = 0; i < 10; ++i) v.step(0.0, 1.3, 0.0);
    for (int i = 0; i < 5; ++i) v.step(0.32, 0.6, 0.0);
    for (int i = 0; i < 3; ++i) v.step(0.0, 0.6, 0.0);
    EXPECT_GT(-v.x.p.z(), 1.8);
}

// A flat street walk on a sensor whose level steps rise 4.5 cm each (mti_g710_foot's outdoor
// straight_walk_70_foot1: +3.6 cm mean, docs/notes/height-aid.md), so that a step now and then
// rises 7.5 cm and is classed a ramp. A lone ramp step between level steps keeps the level run;
// with ramp_confirm_steps 1 (the rule before) each one began a new level 0.1-0.2 m up, the gate
// refused the start level, and the walk ended 0.33 m above its start (here 0.68 m against 0.09 m).
TEST(HeightAid, ALoneRampStepOnAFlatWalkKeepsTheLevel) {
    auto walk = [](const NavConfig& cfg) {
        Walk w{cfg};
        w.step_var = 0.0076 * 0.0076;  // that walk's per-step height std (its steps CSV's sigma_dz)
        int ramps = 0;
        for (int i = 0; i < 40; ++i) {
            const bool lone = i == 16 || i == 21 || i == 23 || i == 30;
            const StepKind k = w.step(0.0, 1.6, lone ? -0.075 : -0.045);
            EXPECT_EQ(k, lone ? StepKind::RampUp : StepKind::Level) << "step " << i;
            ramps += lone;
        }
        EXPECT_EQ(ramps, 4);
        EXPECT_EQ(w.h.height_ramp_steps, 4u);
        return -w.x.p.z();
    };
    const double kept = walk(NavConfig{});
    // 0.09 m is where the level update itself holds a height that rises 4.5 cm a step (each
    // update takes about a third of the offset at these variances); this rule adds nothing.
    EXPECT_LT(std::fabs(kept), 0.12) << "the flat walk must end on its start level";
    NavConfig before;
    before.height.ramp_confirm_steps = 1;
    EXPECT_GT(walk(before), 0.3) << "every ramp step ending the run gives the drift back (the test can fail)";
}

TEST(HeightAid, FloorFromSiteHeightsAndFromTheLevelsWalked) {
    NavConfig site;
    site.height.floor_heights_m.count = 4;
    const double H[4] = {0.0, 3.5, 7.0, 10.5};
    for (int i = 0; i < 4; ++i) site.height.floor_heights_m.m[i] = H[i];
    site.height.start_floor = 1;
    for (const NavConfig& cfg : {site, NavConfig{}}) {
        Walk w{cfg};
        const int base = cfg.height.floor_heights_m.count ? 1 : 0;
        for (int i = 0; i < 10; ++i) w.step(0.0, 1.3, 0.0);
        NavOutput<double> out;
        w.aid.fill(out);
        EXPECT_EQ(out.floor, base);
        EXPECT_GT(out.floor_confidence, 0.99);
        // One storey up the stairs (0.35 m per stride), a landing half-way.
        const double storey = cfg.height.floor_heights_m.count ? 3.5 : 3.0;
        const int n = static_cast<int>(std::lround(storey / 0.35));
        for (int i = 0; i < n; ++i) {
            const StepKind k = w.step(storey / n, 0.6, 0.0);
            EXPECT_EQ(k, StepKind::StairUp);
            if (i == n / 2) {
                w.step(0.0, 0.6, 0.0);  // the landing
                w.aid.fill(out);
                EXPECT_EQ(out.floor, base) << "a landing half-way is the floor below";
            }
        }
        for (int i = 0; i < 10; ++i) EXPECT_EQ(w.step(0.0, 1.3, 0.0), StepKind::Level);
        w.aid.fill(out);
        EXPECT_EQ(out.floor, base + 1);
        EXPECT_GT(out.floor_confidence, 0.9);
        EXPECT_EQ(w.aid.summary().stairs_up, n);
        EXPECT_NEAR(static_cast<double>(w.aid.summary().climbed_m), storey, 1e-9);
    }
}

TEST(HeightAid, LiftRideStartsOnVerticalForceAndEndsWhenSettled) {
    Walk w{NavConfig{}};
    // A walking stance's force transient (0.5 s of 1 m/s^2) starts no ride.
    for (int i = 0; i < 200; ++i) EXPECT_FALSE(w.aid.stance_sample(-1.0, i == 0, w.ekf, w.x, w.h));
    EXPECT_EQ(w.h.lift_rides, 0u);
    // Still foot, no vertical force: no ride.
    for (int i = 0; i < 400; ++i) EXPECT_FALSE(w.aid.stance_sample(0.01, i == 0, w.ekf, w.x, w.h));
    // The cabin accelerates at 0.5 m/s^2 (NED: up is -z): within 0.5 s the ride is on, and the
    // speed the ZUPT held at zero until then is given back to the state.
    int on_at = -1;
    for (int i = 0; i < 400 && on_at < 0; ++i)
        if (w.aid.stance_sample(-0.5, false, w.ekf, w.x, w.h)) on_at = i;
    ASSERT_GE(on_at, 0);
    EXPECT_LT(on_at, 200);
    EXPECT_EQ(w.h.lift_rides, 1u);
    EXPECT_NEAR(w.x.v.z(), -0.5 * (on_at + 1) / 400.0, 0.02);
    // Cruising (no force, 1 m/s): the ride goes on, and the floor follows the cabin one storey
    // up (3 m in 2000 samples; the navigator integrates the height, moved here by hand).
    w.x.v.z() = -1.0;
    NavOutput<double> mid;
    for (int i = 0; i < 2000; ++i) {
        w.x.p.z() -= 3.0 / 2000;
        EXPECT_TRUE(w.aid.stance_sample(0.0, false, w.ekf, w.x, w.h));
        if (i == 1000) w.aid.fill(mid);  // 1.5 m up: still floor 0 (a floor owns up to 3/4 storey)
    }
    EXPECT_EQ(mid.floor, 0);
    NavOutput<double> top;
    w.aid.fill(top);
    EXPECT_EQ(top.floor, 1) << "the floor is updated during the ride";
    // Stopped: ended after lift_settle_s of low force and speed.
    w.x.v.z() = -0.01;
    int off_at = -1;
    for (int i = 0; i < 2000 && off_at < 0; ++i)
        if (!w.aid.stance_sample(0.0, false, w.ekf, w.x, w.h)) off_at = i;
    ASSERT_GE(off_at, 0);
    EXPECT_NEAR(off_at, 400, 150);
    // The first step out of the cabin carries the ride's 3 m: not a stair, not classified.
    EXPECT_EQ(w.aid.on_step(-3.0, 1.0, w.ekf, w.x, w.h), StepKind::Unknown);
    EXPECT_EQ(w.aid.summary().stairs_up, 0u);
    // The next level step is on a level never walked: the floor is a guess, its confidence
    // capped, until a known level.
    EXPECT_EQ(w.step(0.0, 1.3, 0.0), StepKind::Level);
    NavOutput<double> out;
    w.aid.fill(out);
    EXPECT_FALSE(w.aid.summary().height_observed);
    EXPECT_EQ(out.floor, 1);
    EXPECT_LE(out.floor_confidence, 0.5);
}
