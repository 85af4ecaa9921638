// The error-state layout, in the paper's order. Filter code addresses blocks only through these
// names (PX4 EKF2 style), never through literal indices.
#pragma once

namespace insole::nav {

struct StateBlock {
    int idx;  // first index in the error state
    int dof;  // number of elements
};

namespace State {
inline constexpr StateBlock att{0, 3};  // attitude error eps, n frame: C_true = (I + [eps x]) C_est
inline constexpr StateBlock pos{3, 3};  // position error, true - estimate, NED m
inline constexpr StateBlock vel{6, 3};  // velocity error, true - estimate, NED m/s
inline constexpr StateBlock bg{9, 3};   // gyro bias error, true - estimate, rad/s
inline constexpr StateBlock ba{12, 3};  // accelerometer bias error, true - estimate, m/s^2
inline constexpr int size = 15;
inline constexpr StateBlock all[] = {att, pos, vel, bg, ba};
}  // namespace State

// The error of one step of step-wise dead reckoning (OpenShoe): displacement since the step start,
// then heading change; the order of StepEvent::cov.
namespace StepState {
inline constexpr StateBlock dp{0, 3};    // position error difference, NED m
inline constexpr StateBlock dpsi{3, 1};  // yaw error difference, rad
inline constexpr int size = 4;
}  // namespace StepState

static_assert(State::ba.idx + State::ba.dof == State::size, "state layout must be contiguous");

}  // namespace insole::nav
