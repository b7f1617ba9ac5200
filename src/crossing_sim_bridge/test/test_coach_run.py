"""The ROS-free run generator: contiguous deterministic blocks, GPS and tacho consistent with the
speed profile, the truth where the synthesized responses are, the register, welds, flat memory."""
import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import yaml
from pyproj import Geod

from crossing_detector.register import load_register
from aba_acquisition import topics
from crossing_sim_bridge.coach_run import STATUS_FIX, STATUS_NO_FIX, CoachRun
from crossing_sim_bridge.passage_cache import PassageSource
from crossing_sim_bridge.scenario import load_scenario, scenario_from_dict
from crossing_sim_bridge.welds import weld_response

TOPIC_ABA, TOPIC_FIX, TOPIC_VEL, TOPIC_TACHO = (t.name for t in topics.SENSOR_STREAMS)

CONFIG = Path(__file__).resolve().parents[1] / 'config'
SHORT = CONFIG / 'scenario_short.yaml'
#: passages synthesized once per model version and shared by this package's tests
CACHE = Path('/tmp/aba-crossing-test-passages')


@pytest.fixture(scope='module')
def run() -> CoachRun:
    return CoachRun(load_scenario(SHORT), cache_dir=CACHE)


@pytest.fixture(scope='module')
def stream(run):
    """The whole short run: ABA (n_channels, n_samples) and the other events (test only)."""
    aba, others = [], []
    for ev in run.events():
        (aba if ev.topic == TOPIC_ABA else others).append(ev)
    return aba, others


def test_blocks_are_contiguous_and_stamped_from_the_sample_index(run, stream):
    aba, _ = stream
    assert len(aba) == run.n_blocks
    n = run.sc.block_samples
    for k, ev in enumerate(aba):
        b = ev.payload
        assert (b.sequence, b.first_sample_index, b.n_samples) == (k, k * n, n)
        assert b.stamp_ns == run.sc.start_time_ns + round(k * n * 1e9 / run.fs)
        assert ev.time_ns == run.sc.start_time_ns + round((k + 1) * n * 1e9 / run.fs)
        assert b.data.shape == (len(run.channels), n) and b.data.dtype == np.float32


def test_events_are_time_ordered_and_deterministic(run, stream):
    aba, others = stream
    times = [e.time_ns for e in sorted(aba + others, key=lambda e: e.time_ns)]
    merged = [e.time_ns for e in run.events()]
    assert merged == times
    again = CoachRun(load_scenario(SHORT), cache_dir=CACHE)
    for a, b in zip(again.blocks(), (e.payload for e in aba[:40])):
        assert np.array_equal(a.data, b.data)


def test_gps_follows_the_route_and_speed_profile(run, stream):
    _, others = stream
    sc = run.sc
    fixes = [e.payload for e in others if e.topic == TOPIC_FIX]
    vels = [e.payload for e in others if e.topic == TOPIC_VEL]
    assert len(fixes) == int(run.duration_s * sc.gps.rate_hz) + 1
    errors, outage = [], 0
    for f in fixes:
        t = (f.stamp_ns - sc.start_time_ns) / 1e9
        if any(s <= t < s + d for s, d in sc.gps.outages):
            assert f.status == STATUS_NO_FIX and math.isnan(f.latitude_deg)
            outage += 1
            continue
        assert f.status == STATUS_FIX
        s_fix, lateral = sc.route.project(f.latitude_deg, f.longitude_deg)
        p_true = float(sc.kinematics.state(t)[0])
        errors.append(math.hypot(s_fix - (sc.start_m + p_true), lateral))
        assert f.covariance_m2[0] == pytest.approx(sc.gps.sigma_m ** 2)
    assert outage == round(sc.gps.outages[0][1] * sc.gps.rate_hz)
    rms = float(np.sqrt(np.mean(np.square(errors))))
    assert 0.3 * sc.gps.sigma_m < rms < 3.0 * sc.gps.sigma_m     # noisy, at the configured level
    assert len(vels) == len(fixes) - outage
    for v in vels:
        t = (v.stamp_ns - sc.start_time_ns) / 1e9
        speed = math.hypot(v.east_mps, v.north_mps)
        assert speed == pytest.approx(float(sc.kinematics.state(t)[1]), abs=5 * sc.gps.velocity_sigma_mps)
        p = float(sc.kinematics.state(t)[0])
        course = math.degrees(math.atan2(v.east_mps, v.north_mps)) % 360
        assert abs((course - sc.route.heading_deg(sc.start_m + p) + 180) % 360 - 180) < 1.0


def test_tacho_counts_the_true_wheel_with_the_nominal_diameter(run, stream):
    _, others = stream
    sc = run.sc
    readings = [e.payload.reading for e in others if e.topic == TOPIC_TACHO]
    assert len(readings) == int(run.duration_s * sc.tacho.rate_hz)
    scale = 1.0 / (1.0 + sc.coach.wheel_diameter_error)
    pulse_m = math.pi * sc.coach.wheel_diameter_m / sc.tacho.pulses_per_revolution
    last = readings[-1]
    for r in readings[5:]:
        t = (r.stamp_ns - sc.start_time_ns) / 1e9
        p, v = (float(x) for x in sc.kinematics.state(t))
        assert r.direction == 1
        assert r.distance_m == pytest.approx(p * scale, abs=pulse_m)        # drifts by the diameter error
        assert r.speed_mps == pytest.approx(v * scale, rel=0.01)
    # the drift is there: the odometer is short by the diameter error over the run
    p_end = float(sc.kinematics.state((last.stamp_ns - sc.start_time_ns) / 1e9)[0])
    assert p_end - last.distance_m == pytest.approx(p_end * (1 - scale), abs=pulse_m)


def test_truth_marks_where_the_synthesized_responses_are(run, stream):
    aba, _ = stream
    data = np.concatenate([e.payload.data for e in aba], axis=1)
    names = [c.name for c in run.channels]
    source = PassageSource(run.fs, CACHE)
    assert len(run.impacts) == 2 * len(run.sc.crossings)
    for imp in run.impacts:
        spec = next(c for c in run.sc.crossings if c.id == imp.crossing_id)
        speed = max(round(imp.speed_mps / run.sc.synthesis.speed_step_mps) * run.sc.synthesis.speed_step_mps, 0.05)
        passage = source.get(spec, speed, run.sc.synthesis)
        k0 = imp.sample_index - passage.impact_index
        wave = passage.aba_mps2.astype(float)
        lags = np.arange(-400, 401)

        def corr(ch: int) -> np.ndarray:
            seg = data[ch, k0 - 400:k0 + wave.size + 400].astype(float)
            return np.array([np.dot(seg[400 + lag:400 + lag + wave.size], wave) for lag in lags])
        vertical = names.index(next(n for n in imp.channels if n.endswith('_z')))
        c = corr(vertical)
        assert abs(lags[np.argmax(c)]) <= 2, imp          # within 0.1 ms (1 mm at 10 m/s)
        # the other rail's wheel of the same axle does not carry it
        other = next(i for i, ch in enumerate(run.channels)
                     if ch.axle == imp.axle and ch.axis == 'vertical' and ch.side != imp.side)
        assert np.max(np.abs(corr(other))) < 0.3 * c.max()
        assert imp.time_ns == run.sc.start_time_ns + round(imp.sample_index * 1e9 / run.fs)


def test_leading_and_rear_wheels_pass_in_order_at_the_axle_spacing(run):
    for cid in {i.crossing_id for i in run.impacts}:
        lead, rear = (next(i for i in run.impacts if i.crossing_id == cid and i.wheel == w)
                      for w in ('leading', 'rear'))
        assert (lead.axle, rear.axle) == (1, 2)
        spacing_s = 2.5 / lead.speed_mps
        assert (rear.sample_index - lead.sample_index) / run.fs == pytest.approx(spacing_s, rel=0.02)


def test_register_and_geojson_read_back(run, tmp_path):
    run.write_outputs(truth=str(tmp_path / 't.json'), register=str(tmp_path / 'r.csv'),
                      geojson=str(tmp_path / 'r.geojson'))
    for name in ('r.csv', 'r.geojson'):
        reg = load_register(tmp_path / name)
        assert [c.id for c in reg.crossings] == [c.id for c in run.sc.crossings]
        assert not reg.warnings
    reg = load_register(tmp_path / 'r.csv')
    for c in run.sc.crossings:
        row = reg.by_id(c.id)
        along = run.sc.route.heading_deg(c.position_m)
        expect = along if c.orientation == 'facing' else (along + 180) % 360
        assert row.heading_deg == pytest.approx(expect, abs=1e-6)
        assert row.nose_side == c.nose_side


def test_reverse_run_rear_first_coach_swaps_wheels_and_sides(run):
    d = yaml.safe_load(SHORT.read_text())
    d['route']['direction'] = 'reverse'
    d['coach']['front_leading'] = False
    # S3 only, nominal and facing: reached at 34 km/h, the passage S1 of the forward run uses
    d['crossings'] = [dict(c, state='nominal', orientation='facing') for c in d['crossings'] if c['id'] == 'S3']
    rev = CoachRun(scenario_from_dict(d, CONFIG), cache_dir=CACHE)
    assert rev.passages.synthesized == 0
    (row,) = rev.register()
    along = rev.sc.route.heading_deg(260.0)
    assert row.heading_deg == pytest.approx((along + 180.0) % 360.0, abs=1e-6)   # running against the route
    assert row.nose_side == 'right'
    assert {(i.axle, i.wheel) for i in rev.impacts} == {(2, 'leading'), (1, 'rear')}
    # the nose (right looking along the heading) is on the route's left rail; backwards along the
    # route with the coach turned round, the coach's left is the route's left
    assert {i.side for i in rev.impacts} == {'left'}
    lead = next(i for i in rev.impacts if i.wheel == 'leading')
    rear = next(i for i in rev.impacts if i.wheel == 'rear')
    assert lead.sample_index < rear.sample_index
    assert lead.s_m == pytest.approx(260.0 - lead.distance_from_nose_m)          # beyond the nose, running down
    tacho = next(e.payload.reading for e in rev.tacho() if e.payload.reading.pulses > 10)
    assert tacho.direction == -1 and tacho.distance_m < 0
    vel = next(e.payload for e in rev.gps() if e.topic == TOPIC_VEL and e.payload.stamp_ns > rev.sc.start_time_ns)
    t = (vel.stamp_ns - rev.sc.start_time_ns) / 1e9
    s_antenna = rev.sc.start_m - float(rev.sc.kinematics.state(t)[0])
    course = math.degrees(math.atan2(vel.east_mps, vel.north_mps)) % 360
    expect = (rev.sc.route.heading_deg(s_antenna) + 180.0) % 360
    assert abs((course - expect + 180) % 360 - 180) < 1.0


def test_welds_lie_beside_crossings_and_respond_outside_the_crossing_bands(run):
    sc = run.sc
    for c in sc.crossings:
        beside = [w for w in run.welds if w.beside == c.id]
        assert sorted(round(w.s_m - c.position_m, 3) for w in beside) == sorted(sc.welds.beside_crossings_m)
    plain = [w for w in run.welds if not w.beside]
    gaps = np.diff(sorted(w.s_m for w in plain if w.rail == 'left'))
    assert np.all(gaps > sc.welds.spacing_m - 2 * sc.welds.jitter_m - 1e-9)
    for w in run.welds[:6]:
        slow, fast = (weld_response(w, sc.welds, v, run.fs) for v in (5.0, 10.0))
        assert np.max(np.abs(fast)) == pytest.approx(2 * np.max(np.abs(slow)), rel=1e-6)
        spec = np.abs(np.fft.rfft(fast.astype(float))) ** 2
        f = np.fft.rfftfreq(fast.size, 1 / run.fs)
        in_bands = spec[((f >= 230) & (f <= 350)) | ((f >= 460) & (f <= 650))].sum()
        assert in_bands < 0.2 * spec.sum()


def test_memory_stays_flat_over_the_run(run):
    gen = run.blocks()
    for _ in range(60):
        next(gen)
    tracemalloc.start()
    base, _ = tracemalloc.get_traced_memory()
    for _ in range(400):
        next(gen)
    current, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    block_bytes = 4 * len(run.channels) * run.sc.block_samples
    assert current - base < 20 * block_bytes      # 400 blocks went through, a few are alive


def test_crossing_from_an_external_fe_csv_is_placed_at_its_impact(tmp_path):
    fs_fe, t_imp, t_nose = 51200.0, 0.05, 0.03
    t = np.arange(int(0.2 * fs_fe)) / fs_fe
    burst = np.where(t >= t_imp, 80.0 * np.exp(-(t - t_imp) / 0.01) * np.sin(2 * np.pi * 290 * (t - t_imp)), 0.0)
    lines = ['# source: test', '# node: 1', '# units: m/s^2', '# axis: z', '# sign: +1',
             f'# sample_rate_hz: {fs_fe}', '# speed_mps: 10.0', '# direction: facing',
             f'# impact_time_s: {t_imp}', f'# nose_time_s: {t_nose}', 'accel'] + [f'{v:.6f}' for v in burst]
    (tmp_path / 'fe.csv').write_text('\n'.join(lines) + '\n')
    d = yaml.safe_load(SHORT.read_text())
    d['crossings'] = [{'id': 'F1', 'position_m': 170.0, 'nose_side': 'left', 'orientation': 'facing',
                       'fe_file': 'fe.csv'}]
    d['welds'] = {'spacing_m': 0.0, 'beside_crossings_m': []}
    d['background'] = {'level': 0.0}
    fe_run = CoachRun(scenario_from_dict(d, tmp_path), cache_dir=tmp_path / 'cache')
    lead = next(i for i in fe_run.impacts if i.wheel == 'leading')
    assert lead.fe_file == str(tmp_path / 'fe.csv') and lead.state == ''
    assert lead.distance_from_nose_m == pytest.approx((t_imp - t_nose) * 10.0, abs=1e-3)
    assert lead.passage_speed_mps == pytest.approx(10.0)
    n = fe_run.sc.block_samples
    b0 = lead.sample_index // n
    blocks = [b for b in fe_run.blocks() if b0 - 1 <= b.sequence <= b0 + 2]
    data = np.concatenate([b.data for b in blocks], axis=1)
    ch = [c.name for c in fe_run.channels].index(lead.channels[0])
    k = lead.sample_index - blocks[0].first_sample_index
    onset = np.argmax(np.abs(data[ch]) > 1.0)      # silent background: the burst starts at the impact
    assert abs(onset - k) <= 3


@pytest.fixture(scope='module')
def real_line() -> CoachRun:
    """The short route with a 20 s stop, a GPS jump and a reversal at its far end."""
    d = yaml.safe_load(SHORT.read_text())
    d['route'].update(reverse_at_m=290.0, reverse_dwell_s=10.0)
    d['speed'].update(decel_mps2=2.0, stops=[{'at_m': 120.0, 'dwell_s': 20.0}])
    d['gps'] = {**d.get('gps', {}), 'outages': [], 'jumps': [[3.0, 2.0, 30.0, -40.0]]}
    return CoachRun(scenario_from_dict(d, CONFIG), cache_dir=CACHE)


def test_a_stop_is_a_true_stand_still(real_line):
    (a, b), _ = real_line.sc.kinematics.stop_windows_s
    still = [e.payload.reading for e in real_line.tacho()
             if a + 1.0 < (e.time_ns - real_line.sc.start_time_ns) / 1e9 < b - 1.0]
    assert len(still) > 10 and len({r.distance_m for r in still}) == 1    # no pulse at all
    # the tacho speed bound decays with the time since the last pulse
    assert max(r.speed_mps for r in still) < 0.1
    vel = [e.payload for e in real_line.gps() if e.topic == TOPIC_VEL
           and a + 1.0 < (e.payload.stamp_ns - real_line.sc.start_time_ns) / 1e9 < b - 1.0]
    assert max(math.hypot(v.east_mps, v.north_mps) for v in vel) < 5 * real_line.sc.gps.velocity_sigma_mps


def test_a_reversal_runs_back_with_the_tacho_reversed_and_the_crossings_in_the_other_orientation(real_line):
    sc = real_line.sc
    _, (a, b) = sc.kinematics.stop_windows_s
    readings = [e.payload.reading for e in real_line.tacho()]
    t = np.array([(r.stamp_ns - sc.start_time_ns) / 1e9 for r in readings])
    before = [r for r, ti in zip(readings, t) if ti < a and r.pulses > 0]
    after = [r for r, ti in zip(readings, t) if ti > b + 2.0]
    assert {r.direction for r in before} == {1} and {r.direction for r in after} == {-1}
    assert after[-1].distance_m < after[0].distance_m                # the signed odometer runs back
    assert after[-1].distance_m == pytest.approx(0.0, abs=0.5 + 0.01 * 290)   # back at the start
    assert max(w.s_m for w in real_line.welds) > 280.0          # welds all along the covered track
    spec = {c.id: c.orientation for c in sc.crossings}
    flip = {'facing': 'trailing', 'trailing': 'facing'}
    for c in sc.crossings:
        passes = sorted((i for i in real_line.impacts if i.crossing_id == c.id), key=lambda i: i.time_ns)
        assert len(passes) == 4                                      # two wheels, out and back
        out, back = passes[:2], passes[2:]
        assert {i.direction for i in out} == {spec[c.id]} and {i.direction for i in back} == {flip[spec[c.id]]}
        lead = {p.wheel: p.axle for p in out}, {p.wheel: p.axle for p in back}
        assert lead[0]['leading'] == lead[1]['rear']                 # the other end of the coach leads
        assert {i.side for i in out} == {i.side for i in back}       # same rail, same coach side
    vel = [e.payload for e in real_line.gps() if e.topic == TOPIC_VEL and
           (e.payload.stamp_ns - sc.start_time_ns) / 1e9 > b + 5.0]
    v = vel[len(vel) // 2]
    p = float(sc.kinematics.state((v.stamp_ns - sc.start_time_ns) / 1e9)[0])
    course = math.degrees(math.atan2(v.east_mps, v.north_mps)) % 360
    assert abs((course - sc.route.heading_deg(float(sc.route_s(p))) - 180 + 180) % 360 - 180) < 1.0


def test_a_gps_jump_offsets_the_fixes_with_the_usual_covariance(real_line):
    sc = real_line.sc
    fixes = [e.payload for e in real_line.gps() if e.topic == TOPIC_FIX]
    geod = Geod(ellps='WGS84')
    for f in fixes:
        t = (f.stamp_ns - sc.start_time_ns) / 1e9
        lat, lon, _ = sc.route.position(sc.route_s(float(sc.kinematics.state(t)[0])))
        az, _, dist = geod.inv(float(lon[0]), float(lat[0]), f.longitude_deg, f.latitude_deg)
        east, north = dist * math.sin(math.radians(az)), dist * math.cos(math.radians(az))
        jumped = 3.0 <= t < 5.0
        assert f.covariance_m2[0] == pytest.approx(sc.gps.sigma_m ** 2)
        if jumped:
            assert math.hypot(east - 30.0, north + 40.0) < 5 * sc.gps.sigma_m
        else:
            assert math.hypot(east, north) < 5 * sc.gps.sigma_m
