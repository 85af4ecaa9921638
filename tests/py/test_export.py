"""`insole export` (tools/py insole_tools/export.py): the pose tracks of an LCM log as GeoJSON and
as a Foxglove MCAP, read back with the reader libraries (geojson.load, mcap's reader with the
protobuf decoder). The log is written here: two wearers on their per-wearer channels (one with
both feet) and an older sender (pose_v1_t on the bare INSOLE_POSE), plus a channel that is not a
pose."""
import json
import math
import os
import subprocess
import sys

import pytest

lcm = pytest.importorskip('lcm')
geojson = pytest.importorskip('geojson')
pytest.importorskip('mcap')
pytest.importorskip('foxglove_schemas_protobuf')

from insole_tools import export, lcmtypes  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..'))
BIN = os.environ.get('INSOLE_BIN') or os.path.join(REPO, 'build', 'host', 'bin', 'insole')
SITE = {'lat': 59.3293, 'lon': 18.0686, 'alt_m': 20.0}
from test_identity import t  # noqa: E402,F401  (the fixture: the generated types, or skip)


def pose(cls, t_us, n, e, yaw, wid=None, name='', foot=0):
    p = cls()
    p.t_us = t_us
    p.position = [n, e, 0.0]
    p.velocity = [0.0, 0.0, 0.0]
    p.quaternion = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    p.euler = [0.0, 0.0, yaw]
    p.cov_diag = [0.0] * 15
    if wid is not None:
        p.wearer_id, p.wearer_name, p.foot = wid, name, foot
    return p


@pytest.fixture(scope='module')
def log(tmp_path_factory, t):
    path = str(tmp_path_factory.mktemp('exp') / 'crew.lcmlog')
    w = lcm.EventLog(path, 'w', overwrite=True)
    info = t.recording_info_t()
    info.json = '{}'
    w.write_event(0, 'INSOLE_INFO', info.encode())
    for i in range(101):  # 10 s at 10 Hz
        us = i * 100000
        # wearer 7, both feet: 1 m/s north, the feet 0.2 m apart; wearer 9 east; old sender south
        w.write_event(us, 'INSOLE_POSE/7/L', pose(t.pose_t, us, 0.1 * i, -0.1, 0.0, 7, 'Alvarez', 1).encode())
        w.write_event(us, 'INSOLE_POSE/7/R', pose(t.pose_t, us, 0.1 * i, 0.1, 0.0, 7, 'Alvarez', 2).encode())
        w.write_event(us + 1, 'INSOLE_POSE/9/L', pose(t.pose_t, us, 0.0, 0.2 * i, math.pi / 2, 9, 'Baker', 1).encode())
        w.write_event(us + 2, 'INSOLE_POSE', pose(t.pose_v1_t, us, -0.1 * i, 0.0, math.pi).encode())
    w.close()
    return path


def run(*args):
    return subprocess.run([BIN, 'export'] + list(args), capture_output=True, text=True, timeout=120)


def test_geojson_has_a_track_per_wearer_and_foot_anchored_at_the_site(log, tmp_path):
    site = tmp_path / 'site.json'
    site.write_text(json.dumps(SITE))
    out = str(tmp_path / 'crew.geojson')
    r = run(log, '--geojson', out, '--site', str(site))
    assert r.returncode == 0, r.stderr
    assert '404 poses of 4 tracks (101 from older senders)' in r.stderr, r.stderr
    with open(out) as f:
        fc = geojson.load(f)
    assert fc.is_valid and len(fc['features']) == 4
    with open(out) as f:  # the full coordinates (geojson.load rounds them to 6 decimals, 0.1 m)
        feats = {f['id']: f for f in json.load(f)['features']}
    assert sorted(feats) == ['0/U', '7/L', '7/R', '9/L']
    a = feats['7/L']
    assert a['properties']['name'] == 'Alvarez' and a['properties']['foot'] == 'left'
    assert a['properties']['points'] == 11  # 1 Hz of 10 s, both ends
    assert abs(a['properties']['length_m'] - 10.0) < 1e-6
    lon0, lat0, alt0 = a['geometry']['coordinates'][0]
    lon1, lat1, _ = a['geometry']['coordinates'][-1]
    # 10 m north is 10 m over the WGS84 meridian radius at 59.3 deg (6 382.7 km; 1e-9 deg is 0.1 mm),
    # longitude unchanged; 0.1 m west of the site at the start
    e2, s2 = 6.69437999014e-3, math.sin(math.radians(SITE['lat'])) ** 2
    rm = 6378137.0 * (1 - e2) / (1 - e2 * s2) ** 1.5
    assert abs(rm - 6.3827e6) < 200
    assert abs((lat1 - lat0) - math.degrees(10.0 / rm)) < 2e-9
    assert abs(lon1 - lon0) < 1e-12 and lon0 < SITE['lon'] and abs(alt0 - 20.0) < 1e-9
    east = feats['9/L']['geometry']['coordinates'][-1]
    assert abs(east[1] - SITE['lat']) < 1e-12
    rn = 6378137.0 / math.sqrt(1 - e2 * s2)
    assert abs(math.radians(east[0] - SITE['lon']) * rn * math.cos(math.radians(SITE['lat'])) - 20.0) < 1e-3


def test_the_monitors_site_file_anchors_the_export_the_same_way(log, tmp_path):
    # One site file for tools/monitor --site and insole export --site: the "origin" object gives
    # the same coordinates as the top-level fields.
    outs = []
    for name, content in (('top', SITE), ('origin', {'origin': {'lat_deg': SITE['lat'], 'lon_deg': SITE['lon'],
                                                                'alt_m': SITE['alt_m']}, 'height': {'start_floor': 0}})):
        site = tmp_path / (name + '.json')
        site.write_text(json.dumps(content))
        out = tmp_path / (name + '.geojson')
        r = run(log, '--geojson', str(out), '--site', str(site))
        assert r.returncode == 0, r.stderr
        outs.append(json.loads(out.read_text())['features'])
    assert outs[0] == outs[1]
    assert outs[0][0]['geometry']['coordinates'][0][0] != 0.0  # in degrees, not local metres


def test_without_a_site_the_coordinates_are_local_metres_and_say_so(log, tmp_path):
    out = str(tmp_path / 'local.geojson')
    r = run(log, '--geojson', out)
    assert r.returncode == 0, r.stderr
    with open(out) as f:
        fc = geojson.load(f)
    assert 'NOT longitude/latitude' in fc['insole_frame']
    c = {f['id']: f['geometry']['coordinates'] for f in fc['features']}
    assert c['7/R'][-1] == [0.1, 10.0, -0.0] or c['7/R'][-1] == [0.1, 10.0, 0.0]  # ENU: east, north, up
    assert c['0/U'][-1][1] == pytest.approx(-10.0)


def test_mcap_reads_back_with_foxglove_schemas(log, tmp_path):
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory
    site = tmp_path / 'site.json'
    site.write_text(json.dumps(SITE))
    out = str(tmp_path / 'crew.mcap')
    r = run(log, '--mcap', out, '--site', str(site), '--mcap-hz', '0')
    assert r.returncode == 0, r.stderr
    n, schemas, last = {}, {}, {}
    with open(out, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            n[channel.topic] = n.get(channel.topic, 0) + 1
            schemas[channel.topic] = schema.name
            last[channel.topic] = (message.log_time, decoded)
    assert schemas['/insole/7/L/pose'] == 'foxglove.PoseInFrame'
    assert schemas['/insole/7/L/fix'] == 'foxglove.LocationFix'
    assert schemas['/insole/9/L/track'] == 'foxglove.PosesInFrame'
    assert n['/insole/7/L/pose'] == 101 and n['/insole/0/U/pose'] == 101 and n['/insole/9/L/track'] == 1
    t_ns, p = last['/insole/9/L/pose']
    assert t_ns == (100 * 100000 + 1) * 1000
    # ENU: 20 m east is x = 20; heading east (yaw 90 deg from north) is ENU yaw 0: identity-like
    # quaternion of the FLU body (w = +-1)
    assert p.pose.position.x == pytest.approx(20.0) and p.pose.position.y == pytest.approx(0.0)
    assert abs(abs(p.pose.orientation.w) - 1.0) < 1e-9
    _, north = last['/insole/7/L/pose']
    # heading north (yaw 0) is ENU yaw +90 deg: w = z = sqrt(1/2)
    assert abs(abs(north.pose.orientation.w) - math.sqrt(0.5)) < 1e-9
    assert abs(abs(north.pose.orientation.z) - math.sqrt(0.5)) < 1e-9
    _, track = last['/insole/7/R/track']
    assert len(track.poses) == 11 and track.poses[-1].position.y == pytest.approx(10.0)
    _, fix = last['/insole/7/L/fix']
    assert fix.latitude > SITE['lat']


def test_bad_input_is_a_clear_error(log, tmp_path):
    bad = tmp_path / 'bad_site.json'
    bad.write_text('{"lat": 95, "lon": 1}')
    r = run(log, '--geojson', str(tmp_path / 'x.geojson'), '--site', str(bad))
    assert r.returncode == 2 and 'field lat is 95' in r.stderr, r.stderr
    bad.write_text('{"lon": 1}')
    r = run(log, '--geojson', str(tmp_path / 'x.geojson'), '--site', str(bad))
    assert r.returncode == 2 and 'field lat missing' in r.stderr, r.stderr
    bad.write_text('{"origin": {"lat_deg": 59.3, "lon_deg": "east"}}')
    r = run(log, '--geojson', str(tmp_path / 'x.geojson'), '--site', str(bad))
    assert r.returncode == 2 and "field origin.lon_deg is 'east'" in r.stderr and 'bad_site.json' in r.stderr, r.stderr
    r = run(str(tmp_path / 'none.lcmlog'), '--geojson', str(tmp_path / 'x.geojson'))
    assert r.returncode == 2 and 'no such file' in r.stderr, r.stderr
    r = run(log)
    assert r.returncode == 2 and '--geojson' in r.stderr
    empty = str(tmp_path / 'empty.lcmlog')
    lcm.EventLog(empty, 'w', overwrite=True).close()
    r = run(empty, '--geojson', str(tmp_path / 'x.geojson'))
    assert r.returncode == 2 and 'no INSOLE_POSE message' in r.stderr, r.stderr


def test_the_enu_conversion_of_a_pose():
    # pitch up 10 deg facing north: the FLU body's pitch is the same angle, nose up
    pitch = math.radians(10)
    q = (math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0)
    pos, qe = export.ned_pose_to_enu((0, 0, 1.0, 2.0, -3.0) + q)
    assert pos == (2.0, 1.0, 3.0)
    # the body x axis (toe) in ENU: north and up
    w, x, y, z = qe
    fwd = (1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y))
    assert fwd[0] == pytest.approx(0.0, abs=1e-12) and fwd[1] == pytest.approx(math.cos(pitch))
    assert fwd[2] == pytest.approx(math.sin(pitch))
