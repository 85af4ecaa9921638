"""Reads an LCM event log (a canonical recording) with the generated Python types of sim/lcmtypes."""
import sys


def read_events(path, lcmtypes_py):
    """({channel: [(timestamp, decoded message), ...]}, [every event's timestamp in file order]);
    raw bytes for channels without a type."""
    sys.path.insert(0, lcmtypes_py)
    import lcm
    from insole import health_t, pose_t, raw_frame_t, recording_info_t, step_t
    types = {'INSOLE_INFO': recording_info_t, 'INSOLE_RAW': raw_frame_t, 'INSOLE_POSE': pose_t,
             'INSOLE_STEP': step_t, 'INSOLE_HEALTH': health_t}
    out, stamps = {}, []
    for ev in lcm.EventLog(path, 'r'):
        t = types.get(ev.channel)
        out.setdefault(ev.channel, []).append((ev.timestamp, t.decode(ev.data) if t else ev.data))
        stamps.append(ev.timestamp)
    return out, stamps
