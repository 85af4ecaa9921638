"""Export the pose tracks of an insole LCM log for the rest of the world.

    python -m insole_tools export LOG [--geojson OUT.geojson] [--mcap OUT.mcap] [--site SITE.json]
    insole export LOG ...                     (the same: `insole export` runs this verb)

LOG is any LCM event log with INSOLE_POSE messages: a crew log of `insole crew-sim`, a capture
of `lcm-logger`, a recording of `insole record --stream both`. Every wearer and foot is its own
track, keyed by the identity in the message (docs/protocol.md#identity); the per-wearer channels
(INSOLE_POSE/7/L) and the bare INSOLE_POSE are both read, and a message of an older sender (the
v1 layout) reads as wearer 0, foot unknown.

--geojson: a FeatureCollection, one LineString per wearer and foot (properties: wearer_id, name,
  foot, points, t_start_s, t_end_s, length_m). With --site giving the site's origin as a latitude
  and longitude, the coordinates are WGS84 [lon, lat, alt] (RFC 7946) from the local NED frame by
  a local tangent-plane approximation (good to millimetres over a few kilometres). Without it, the
  coordinates are local ENU metres [east, north, up] from the start point, NOT longitude and
  latitude: the collection then says so in "insole_frame" and its "crs" member.
--mcap: a Foxglove MCAP file with the well-known protobuf schemas (foxglove.PoseInFrame per pose
  on /insole/<id>/<L|R|U>/pose, frame "site" in ENU metres, x east, y north, z up; one
  foxglove.PosesInFrame per track on /insole/<id>/<L|R|U>/track at its last pose; with a site
  lat/lon also foxglove.LocationFix on /insole/<id>/<L|R|U>/fix), so Foxglove opens the mission.
  Log times are the LCM event times.

SITE.json: {"origin": {"lat_deg": deg, "lon_deg": deg, "alt_m": m, "north_deg": deg}} (the site
file tools/monitor reads; or the same at top level as "lat", "lon", "alt_m", "north_deg"; alt_m and
north_deg optional, 0:
  the site frame's north axis is true north; else its bearing clockwise from true north)}.
"""
import argparse
import json
import math
import os
import sys

from . import lcmtypes

POSE_BASE = 'INSOLE_POSE'
EARTH_R = 6378137.0  # WGS84 equatorial radius, m
E2 = 6.69437999014e-3  # WGS84 first eccentricity squared


class ExportError(Exception):
    pass


def load_site(path):
    """The site's origin from a site file, as ned_to_geodetic takes it: {lat, lon (degrees), alt_m,
    north_deg}. One site file serves `insole export --site` and `tools/monitor --site`; it gives
    the origin either as an object "origin": {"lat_deg", "lon_deg", "alt_m", "north_deg"} (the
    latter two optional, 0) or as top-level "lat", "lon", "alt_m", "north_deg"."""
    try:
        with open(path) as f:
            site = json.load(f)
    except OSError as e:
        raise ExportError('%s: cannot read: %s' % (path, e.strerror or e)) from None
    except json.JSONDecodeError as e:
        raise ExportError('%s: line %d: not JSON: %s' % (path, e.lineno, e.msg)) from None
    if not isinstance(site, dict):
        raise ExportError('%s: expected a JSON object with "origin": {"lat_deg", "lon_deg"} or "lat", "lon"' % path)
    if 'origin' in site:
        obj, prefix, names = site['origin'], 'origin.', ('lat_deg', 'lon_deg', 'alt_m', 'north_deg')
        if not isinstance(obj, dict):
            raise ExportError('%s: field origin: expected an object {"lat_deg", "lon_deg"[, "alt_m", "north_deg"]}' % path)
    else:
        obj, prefix, names = site, '', ('lat', 'lon', 'alt_m', 'north_deg')
    out = {}
    for key, name, lo, hi, default in zip(('lat', 'lon', 'alt_m', 'north_deg'), names,
                                          (-90.0, -180.0, -1000.0, -360.0), (90.0, 180.0, 10000.0, 360.0),
                                          (None, None, 0.0, 0.0)):
        v = obj.get(name, default)
        if v is None:
            raise ExportError('%s: field %s%s missing (a site origin needs %s%s and %s%s in degrees)'
                              % (path, prefix, name, prefix, names[0], prefix, names[1]))
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
            raise ExportError('%s: field %s%s is %r: expected a number in [%g, %g]' % (path, prefix, name, v, lo, hi))
        out[key] = float(v)
    return out


def ned_to_geodetic(site, n, e, d):
    """Local NED (m, site frame) -> (lon, lat, alt) in degrees / m on the tangent plane at the site
    (`site`: lat, lon in degrees, alt_m, north_deg the site frame's rotation from north), with the
    meridian and prime vertical radii of curvature at the site's height (within a few cm over a
    site of a few hundred m). tools/monitor's exports use it too."""
    a = math.radians(site['north_deg'])
    north = n * math.cos(a) - e * math.sin(a)
    east = n * math.sin(a) + e * math.cos(a)
    lat0 = math.radians(site['lat'])
    s = math.sin(lat0)
    rn = EARTH_R / math.sqrt(1.0 - E2 * s * s)           # prime vertical radius
    rm = rn * (1.0 - E2) / (1.0 - E2 * s * s)            # meridian radius
    h0 = site['alt_m']
    lat = site['lat'] + math.degrees(north / (rm + h0))
    lon = site['lon'] + math.degrees(east / ((rn + h0) * math.cos(lat0)))
    return lon, lat, h0 - d


def read_tracks(path, types):
    """{(wearer_id, foot): {'name', 'points': [(log_us, t_us, n, e, d, qw, qx, qy, qz)]}} and counts."""
    import lcm
    try:
        log = lcm.EventLog(path, 'r')
    except (IOError, OSError) as e:
        raise ExportError('%s: cannot open as an LCM log: %s' % (path, e)) from None
    tracks = {}
    counts = {'events': 0, 'poses': 0, 'v1': 0, 'bad': 0}
    bad_first = None
    try:
        for ev in log:
            counts['events'] += 1
            try:
                base, cid, cfoot = lcmtypes.parse_channel(ev.channel)
            except ValueError:
                continue
            if base != POSE_BASE:
                continue
            try:
                m, version = lcmtypes.decode('pose_t', ev.data, types)
            except ValueError as e:
                counts['bad'] += 1
                bad_first = bad_first or 'event %d on %s: %s' % (ev.eventnum, ev.channel, e)
                continue
            vals = list(m.position) + list(m.quaternion)
            if not all(math.isfinite(v) for v in vals):
                counts['bad'] += 1
                bad_first = bad_first or 'event %d on %s: non-finite position or attitude' % (ev.eventnum, ev.channel)
                continue
            if version == 1:
                counts['v1'] += 1
            key = (m.wearer_id or cid, m.foot or cfoot)
            tr = tracks.setdefault(key, {'name': m.wearer_name, 'points': []})
            tr['name'] = tr['name'] or m.wearer_name
            tr['points'].append((ev.timestamp, m.t_us, *m.position, *m.quaternion))
            counts['poses'] += 1
    except (IOError, OSError, ValueError) as e:
        raise ExportError('%s: damaged after event %d: %s' % (path, counts['events'], e)) from None
    counts['bad_first'] = bad_first
    return tracks, counts


def decimate(points, hz):
    """Points at most `hz` per second of the sender's clock (the first and last always kept)."""
    if hz <= 0 or len(points) < 3:
        return list(points)
    period = 1e6 / hz
    out, next_us = [], None
    for p in points:
        if next_us is None or p[1] >= next_us:
            out.append(p)
            next_us = p[1] + period
    if out[-1] is not points[-1]:
        out.append(points[-1])
    return out


def track_label(key):
    return '%d/%s' % (key[0], lcmtypes.FOOT_LETTERS.get(key[1], 'U'))


def write_geojson(tracks, out, site, hz):
    import geojson
    feats = []
    for key in sorted(tracks):
        tr = tracks[key]
        pts = decimate(tr['points'], hz)
        if site:
            coords = [ned_to_geodetic(site, p[2], p[3], p[4]) for p in pts]
        else:
            coords = [(p[3], p[2], -p[4]) for p in pts]  # ENU metres
        if len(coords) == 1:
            coords = coords * 2  # a LineString needs two positions
        length = sum(math.hypot(b[2] - a[2], b[3] - a[3]) for a, b in zip(tr['points'], tr['points'][1:]))
        props = {'wearer_id': key[0], 'name': tr['name'], 'foot': lcmtypes.FOOT_NAMES.get(key[1], 'unknown'),
                 'points': len(pts), 't_start_s': tr['points'][0][1] * 1e-6, 't_end_s': tr['points'][-1][1] * 1e-6,
                 'length_m': round(length, 3)}
        feats.append(geojson.Feature(geometry=geojson.LineString([list(c) for c in coords], precision=9),
                                     properties=props, id=track_label(key)))
    fc = geojson.FeatureCollection(feats)
    if site:
        fc['insole_frame'] = 'WGS84 lon/lat/alt from the site origin %.7f, %.7f (local tangent plane)' % (site['lat'], site['lon'])
    else:
        fc['insole_frame'] = 'local ENU metres [east, north, up] from the start point: NOT longitude/latitude (no --site)'
        fc['crs'] = {'type': 'name', 'properties': {'name': 'insole:local-ENU-metres'}}
    if not fc.is_valid:
        raise ExportError('internal: invalid GeoJSON: %s' % fc.errors())
    with open(out, 'w') as f:
        json.dump(fc, f)  # geojson.dump would round the coordinates again to 6 decimals (0.1 m)
    return len(feats)


def _quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


# ENU <- NED (swap x/y, negate z) and FRD body -> FLU body, as quaternions (w, x, y, z).
_Q_ENU_NED = (0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0)
_Q_FRD_FLU = (0.0, 1.0, 0.0, 0.0)


def ned_pose_to_enu(p):
    """(n, e, d, qw, qx, qy, qz) body FRD -> NED  ->  (x east, y north, z up), quaternion body FLU -> ENU."""
    q = _quat_mul(_quat_mul(_Q_ENU_NED, p[5:9]), _Q_FRD_FLU)
    return (p[3], p[2], -p[4]), q


def write_mcap(tracks, out, site, hz):
    from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
    from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
    from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
    from foxglove_schemas_protobuf.Pose_pb2 import Pose
    from mcap_protobuf.writer import Writer

    def fill(pose, p):
        pos, q = ned_pose_to_enu(p)
        pose.position.x, pose.position.y, pose.position.z = pos
        pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = q

    def stamp(msg, log_us):
        msg.timestamp.seconds = int(log_us // 1000000)
        msg.timestamp.nanos = int(log_us % 1000000) * 1000

    # Every message in log-time order across tracks (MCAP readers expect it; the chunk index allows any).
    items = []
    for key, tr in tracks.items():
        for p in decimate(tr['points'], hz):
            items.append((p[0], key, p))
    items.sort(key=lambda x: (x[0], x[1]))
    n = 0
    with open(out, 'wb') as f, Writer(f) as w:
        for log_us, key, p in items:
            topic = '/insole/%s' % track_label(key)
            m = PoseInFrame()
            stamp(m, log_us)
            m.frame_id = 'site'
            fill(m.pose, p)
            w.write_message(topic + '/pose', m, log_time=int(log_us * 1000), publish_time=int(log_us * 1000))
            n += 1
            if site:
                lon, lat, alt = ned_to_geodetic(site, p[2], p[3], p[4])
                fix = LocationFix()
                stamp(fix, log_us)
                fix.frame_id = 'site'
                fix.latitude, fix.longitude, fix.altitude = lat, lon, alt
                fix.position_covariance_type = LocationFix.UNKNOWN
                w.write_message(topic + '/fix', fix, log_time=int(log_us * 1000), publish_time=int(log_us * 1000))
                n += 1
        for key in sorted(tracks):
            tr = tracks[key]
            last = tr['points'][-1][0]
            m = PosesInFrame()
            stamp(m, last)
            m.frame_id = 'site'
            for p in decimate(tr['points'], 1.0):
                pose = Pose()
                fill(pose, p)
                m.poses.append(pose)
            w.write_message('/insole/%s/track' % track_label(key), m, log_time=int(last * 1000),
                            publish_time=int(last * 1000))
            n += 1
    return n


def main(argv=None):
    ap = argparse.ArgumentParser(prog='insole export', usage='insole export LOG [--geojson OUT] [--mcap OUT] '
                                 '[--site SITE.json] [--geojson-hz HZ] [--mcap-hz HZ]', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('log', metavar='LOG', help='LCM event log with INSOLE_POSE messages')
    ap.add_argument('--geojson', metavar='OUT', help='write a GeoJSON FeatureCollection, a LineString per wearer and foot')
    ap.add_argument('--mcap', metavar='OUT', help='write an MCAP file with Foxglove schemas')
    ap.add_argument('--site', metavar='SITE.json', help='site file: "origin": {"lat_deg", "lon_deg"[, "alt_m", "north_deg"]} (or top-level "lat", "lon", ...)')
    ap.add_argument('--geojson-hz', type=float, metavar='HZ', default=1.0, help='track points per second in the GeoJSON (default 1; 0 all)')
    ap.add_argument('--mcap-hz', type=float, metavar='HZ', default=10.0, help='poses per second and track in the MCAP (default 10; 0 all)')
    a = ap.parse_args(argv)
    if not a.geojson and not a.mcap:
        ap.error('give --geojson OUT and/or --mcap OUT')
    for name in ('geojson_hz', 'mcap_hz'):
        v = getattr(a, name)
        if not math.isfinite(v) or v < 0:
            ap.error('--%s must be >= 0' % name.replace('_', '-'))
    try:
        types = lcmtypes.load()
        site = load_site(a.site) if a.site else None
        if not os.path.isfile(a.log):
            raise ExportError('%s: no such file' % a.log)
        tracks, counts = read_tracks(a.log, types)
        if counts['bad_first']:
            print('insole export: warning: %s: %d pose messages skipped, first: %s'
                  % (a.log, counts['bad'], counts['bad_first']), file=sys.stderr)
        if not tracks:
            raise ExportError('%s: no INSOLE_POSE message in %d events' % (a.log, counts['events']))
        msg = []
        if a.geojson:
            msg.append('%d tracks to %s' % (write_geojson(tracks, a.geojson, site, a.geojson_hz), a.geojson))
        if a.mcap:
            msg.append('%d messages to %s' % (write_mcap(tracks, a.mcap, site, a.mcap_hz), a.mcap))
    except (ExportError, lcmtypes.LcmTypesError) as e:
        print('insole export: error: %s' % e, file=sys.stderr)
        return 2 if isinstance(e, ExportError) else 1
    print('insole export: %s: %d poses of %d tracks (%d from older senders); wrote %s%s'
          % (a.log, counts['poses'], len(tracks), counts['v1'], ', '.join(msg),
             '' if site else ' (local ENU metres: no --site)'), file=sys.stderr)
    return 0
