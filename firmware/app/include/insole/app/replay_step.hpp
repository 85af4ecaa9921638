// One replay step, shared by the QEMU image and the host reference so both run exactly the same
// code around the navigator: record -> ImuSample<float> -> Navigator<float> -> pose record.
#pragma once

#include "insole/app/replay_record.hpp"
#include "insole/nav/navigator.hpp"

namespace insole::app {

inline PoseRecord replay_step(nav::Navigator<float>& navigator, const ImuRecord& in,
                              nav::NavOutput<float>& out) {
    nav::ImuSample<float> s;
    s.t_us = in.t_us;
    s.accel = nav::Vec3<float>(in.accel[0], in.accel[1], in.accel[2]);
    s.gyro = nav::Vec3<float>(in.gyro[0], in.gyro[1], in.gyro[2]);
    s.mag = nav::Vec3<float>(in.mag[0], in.mag[1], in.mag[2]);
    s.mag_valid = (in.flags & kImuMagValid) != 0;
    const bool accepted = navigator.process(s, out);
    PoseRecord p;
    p.t_us = in.t_us;
    for (int i = 0; i < 3; ++i) {
        p.pos[i] = out.pos[i];
        p.vel[i] = out.vel[i];
        p.euler[i] = out.euler[i];
    }
    p.flags = (out.stance ? kPoseStance : 0u) |
              (out.mode == nav::NavMode::Navigating ? kPoseNavigating : 0u) |
              (out.step_event ? kPoseStep : 0u) | (accepted ? kPoseAccepted : 0u);
    return p;
}

}  // namespace insole::app
