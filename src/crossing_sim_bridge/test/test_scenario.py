"""Scenario files: the shipped ones load, bad ones fail with a message naming the problem."""
import copy
from collections import Counter
from pathlib import Path

import pytest
import yaml

from crossing_sim_bridge.scenario import ScenarioError, load_scenario, scenario_from_dict

CONFIG = Path(__file__).resolve().parents[1] / 'config'
NAN, INF = float('nan'), float('inf')
SHIPPED = ['scenario_example.yaml', 'scenario_short.yaml', 'scenario_demo.yaml',
           'scenario_demo_repaired.yaml', 'scenario_calibration.yaml', 'scenario_benchmark.yaml',
           'bench_curves_r190.yaml', 'bench_tunnel_r600.yaml', 'bench_reversal_r2000.yaml']


def short_dict() -> dict:
    return yaml.safe_load((CONFIG / 'scenario_short.yaml').read_text())


@pytest.mark.parametrize('name', SHIPPED)
def test_shipped_scenarios_load(name):
    sc = load_scenario(CONFIG / name)
    assert sc.crossings, name
    assert sc.duration_s > 0
    assert all(0 <= c.position_m <= sc.route.length_m for c in sc.crossings)


def test_short_scenario_is_short():
    sc = load_scenario(CONFIG / 'scenario_short.yaml')
    assert 300 <= sc.run_length_m <= 500
    assert sc.duration_s < 60
    assert 2 <= len(sc.crossings) <= 3
    assert {c.orientation for c in sc.crossings} == {'facing', 'trailing'}


def test_demo_covers_states_directions_speeds_and_repair():
    demo = load_scenario(CONFIG / 'scenario_demo.yaml')
    repaired = load_scenario(CONFIG / 'scenario_demo_repaired.yaml')
    assert {'nominal', 'type1', 'type2'} <= {c.state for c in demo.crossings}
    assert {c.orientation for c in demo.crossings} == {'facing', 'trailing'}
    speeds = {round(float(demo.kinematics.speed_at_distance(demo.sign * (c.position_m - demo.start_m))) * 3.6)
              for c in demo.crossings}
    assert len(speeds) >= 2
    assert demo.duration_s < 300
    changed = {c.id: (c.state, r.state) for c, r in zip(demo.crossings, repaired.crossings) if c.state != r.state}
    assert list(changed.values()) == [('type2', 'repaired')]
    assert [c.position_m for c in demo.crossings] == [c.position_m for c in repaired.crossings]


def test_calibration_spans_the_line_speeds_both_directions():
    """Four speeds over 26-40 km/h, four crossings per direction and speed (issue 15: two
    references at each of two speeds could not pin the speed exponent)."""
    sc = load_scenario(CONFIG / 'scenario_calibration.yaml')
    assert {c.state for c in sc.crossings} == {'nominal'}
    combos = Counter((c.orientation, round(float(sc.kinematics.speed_at_distance(c.position_m - sc.start_m)) * 3.6, 1))
                     for c in sc.crossings)
    assert set(combos) == {(o, v) for o in ('facing', 'trailing') for v in (26.0, 31.0, 35.5, 40.0)}
    assert set(combos.values()) == {4}


def test_benchmark_route():
    """Issue 15 benchmark: >= 60 crossings, 40 nominal, both directions, 26-40 km/h, an outage."""
    sc = load_scenario(CONFIG / 'scenario_benchmark.yaml')
    states = Counter(c.state for c in sc.crossings)
    assert len(sc.crossings) >= 60 and states['nominal'] == 40
    assert {'type1', 'type2', 'repaired'} <= set(states)
    assert {c.orientation for c in sc.crossings} == {'facing', 'trailing'}
    speeds = [float(sc.kinematics.speed_at_distance(c.position_m - sc.start_m)) * 3.6 for c in sc.crossings]
    assert 26.0 <= min(speeds) < 29.0 and 37.0 < max(speeds) <= 40.0
    assert sc.gps.outages


def _error(mutate) -> str:
    d = short_dict()
    mutate(d)
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(d, CONFIG)
    return str(info.value)


@pytest.mark.parametrize('mutate, expected', [
    (lambda d: d['crossings'][0].update(state='cracked'), "crossings[0].state: unknown crossing state 'cracked'"),
    (lambda d: d['speed'].update(profile=[[0, 30], [100, 0]]), 'speed 0 km/h is below the minimum 1 km/h'),
    (lambda d: d['speed'].update(profile=[[0, -5]]), 'below the minimum'),
    (lambda d: d['speed'].update(profile=[[0, 0.001]]), 'below the minimum'),
    (lambda d: d['route'].update(points=[[52.09, 5.11]]), 'route needs at least 2 points'),
    (lambda d: d['crossings'][1].update(position_m=900.0), "crossing 'S2' at 900 m is off the route"),
    (lambda d: d['crossings'][0].update(position_m=1.0), 'is not passed completely'),
    (lambda d: (d['crossings'][0].pop('position_m'), d['crossings'][0].update(lat=52.2, lon=5.3)),
     'm off the route'),
    (lambda d: d['crossings'][0].update(orientation='sideways'), "orientation: 'sideways' is not one of"),
    (lambda d: d['crossings'][0].update(nose_side='middle'), 'nose_side'),
    (lambda d: d['crossings'][2].update(id='S1'), "'S1' appears twice"),
    (lambda d: d['crossings'][0].update(colour='red'), "unknown key(s) ['colour']"),
    (lambda d: d.update(sped={}), "unknown key(s) ['sped']"),
    (lambda d: d['coach'].update(channels=d['coach']['channels'][:2]), 'need vertical channels on both sides'),
    (lambda d: d['gps'].update(outages=[[5.0, 0.0]]), 'duration_s > 0'),
    (lambda d: d['gps'].update(sigma_m='big'), 'gps.sigma_m: expected a number'),
    (lambda d: d['crossings'][0].update(fe_file='missing.csv', state=None), 'does not exist'),
    (lambda d: d.update(start_time='yesterday'), 'start_time'),
    (lambda d: d.update(sample_rate_hz=4000.0), 'sample_rate_hz: 4000.0 is invalid'),
    (lambda d: d['route'].update(corner_radius_m=100.0), 'route.corner_radius_m: 100.0 is invalid, must be >= 150 m'),
    (lambda d: d['route'].update(corner_radius_m=50000.0), 'the corner arcs of radius 50000 m need'),
    (lambda d: d['speed'].update(stops=[{'at_m': 900.0, 'dwell_s': 10.0}]),
     'speed.stops[0].at_m: 900 m is not inside the run'),
    (lambda d: d['speed'].update(stops=[{'at_m': 5.0, 'dwell_s': 10.0}]), 'no room to brake'),
    (lambda d: d['speed'].update(stops=[{'at_m': 100.0}]), 'speed.stops[0].dwell_s: required'),
    (lambda d: d['speed'].update(decel_mps2=0.0), 'speed.decel_mps2: 0.0 is invalid'),
    (lambda d: d['route'].update(start_m=100.0, reverse_at_m=50.0),
     'route.reverse_at_m: 50 m does not lie forward of start_m 100 m'),
    (lambda d: d['route'].update(reverse_at_m=250.0, end_m=280.0), 'route.end_m: not with reverse_at_m'),
    (lambda d: d['route'].update(reverse_at_m=5000.0), 'route.reverse_at_m: 5000 m is off the route'),
    (lambda d: d['gps'].update(jumps=[[5.0, 0.0, 20.0, 0.0]]), 'gps.jumps[0]: need start_s >= 0 and duration_s > 0'),
    (lambda d: d['gps'].update(jumps=[[5.0, 2.0, 20.0]]), 'gps.jumps[0]: expected [number, number, number, number]'),
    # probe of issue 16: non-finite numbers, zero dwell, spans after the run, coinciding crossings
    (lambda d: d['gps'].update(jumps=[[5.0, 2.0, NAN, 0.0]]),
     'gps.jumps[0]: expected [number, number, number, number]'),
    (lambda d: d['gps'].update(jumps=[[5.0, 2.0, 0.0, INF]]), 'gps.jumps[0]: expected'),
    (lambda d: d['gps'].update(jumps=[[NAN, 2.0, 20.0, 0.0]]), 'gps.jumps[0]: expected'),
    (lambda d: d['gps'].update(outages=[[NAN, 2.0]]), 'gps.outages[0]: expected [number, number]'),
    (lambda d: d['gps'].update(outages=[[2.0, INF]]), 'gps.outages[0]: expected [number, number]'),
    (lambda d: d['gps'].update(jumps=[[5000.0, 2.0, 20.0, 0.0]]), 'gps.jumps[0]: start_s 5000 s is after the end'),
    (lambda d: d['gps'].update(outages=[[5000.0, 2.0]]), 'gps.outages[0]: start_s 5000 s is after the end'),
    (lambda d: d['speed'].update(stops=[{'at_m': 100.0, 'dwell_s': 0.0}]), 'speed.stops[0].dwell_s: 0.0 is invalid'),
    (lambda d: d['speed'].update(stops=[{'at_m': 100.0, 'dwell_s': NAN}]), 'speed.stops[0].dwell_s: nan is invalid'),
    (lambda d: d['gps'].update(sigma_m=INF), 'gps.sigma_m: inf is invalid, must be a finite number'),
    (lambda d: d['route'].update(altitude_m=NAN), 'route.altitude_m: nan is invalid, must be a finite number'),
    (lambda d: d['coach'].update(wheel_diameter_m=INF), 'coach.wheel_diameter_m: inf is invalid'),
    (lambda d: d.update(sample_rate_hz=INF), 'sample_rate_hz: inf is invalid'),
    (lambda d: d['welds'].update(spacing_m=INF), 'welds.spacing_m: inf is invalid'),
    (lambda d: d['route'].update(corner_radius_m=INF), 'route.corner_radius_m: inf is invalid'),
    (lambda d: d['crossings'][1].update(position_m=81.0), "'S1' at 80 m and 'S2' at 81 m are closer than their"),
])
def test_validation_errors_name_the_problem(mutate, expected):
    assert expected in _error(mutate)


def test_crossing_given_by_lat_lon_is_projected_onto_the_route():
    d = short_dict()
    sc = scenario_from_dict(d, CONFIG)
    lat, lon, _ = sc.route.position(170.0)
    d2 = copy.deepcopy(d)
    d2['crossings'][1].pop('position_m')
    d2['crossings'][1].update(lat=float(lat[0]), lon=float(lon[0]))
    sc2 = scenario_from_dict(d2, CONFIG)
    assert sc2.crossings[1].position_m == pytest.approx(170.0, abs=0.01)


def test_base_merges_crossings_by_id(tmp_path):
    (tmp_path / 'a.yaml').write_text((CONFIG / 'scenario_short.yaml').read_text())
    (tmp_path / 'b.yaml').write_text('base: a.yaml\nname: b\ncrossings:\n  - {id: S2, state: repaired}\n')
    sc = load_scenario(tmp_path / 'b.yaml')
    assert sc.name == 'b'
    assert [c.state for c in sc.crossings] == ['nominal', 'repaired', 'type2']
    (tmp_path / 'c.yaml').write_text('base: c.yaml\n')
    with pytest.raises(ScenarioError, match='loops back'):
        load_scenario(tmp_path / 'c.yaml')


def test_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_scenario(tmp_path / 'nope.yaml')


def test_stops_and_reversal_shape_the_run():
    d = short_dict()
    d['route'].update(reverse_at_m=290.0, reverse_dwell_s=15.0)
    d['speed'].update(decel_mps2=2.0, stops=[{'at_m': 120.0, 'dwell_s': 30.0}])
    sc = scenario_from_dict(d, CONFIG)
    assert sc.run_length_m == pytest.approx(2 * 290.0) and sc.end_m == sc.start_m
    (a1, b1), (a2, b2) = sc.kinematics.stop_windows_s
    assert (b1 - a1, b2 - a2) == (pytest.approx(30.0), pytest.approx(15.0))
    p, v = sc.kinematics.state([0.5 * (a1 + b1), 0.5 * (a2 + b2)])
    assert p.tolist() == pytest.approx([120.0, 290.0]) and v.tolist() == [0.0, 0.0]
    assert sc.route_s([100.0, 290.0, 400.0]).tolist() == pytest.approx([100.0, 290.0, 180.0])
    assert sc.route_sign_at([100.0, 400.0]).tolist() == [1, -1]
    assert [leg[3] for leg in sc.legs] == [1, -1]


@pytest.mark.parametrize('key, value, message', [
    ('route', {'corner_radius_m': 60000.0}, 'corner arcs of radius'),
    ('speed', {'stops': [{'at_m': 900.0, 'dwell_s': 10.0}]}, 'is not inside the run'),
    ('route', {'start_m': 100.0, 'reverse_at_m': 50.0}, 'does not lie forward of start_m'),
    ('gps', {'jumps': [[5.0, 2.0, NAN, 0.0]]}, 'gps.jumps[0]: expected'),     # YAML .nan
    ('speed', {'stops': [{'at_m': 100.0, 'dwell_s': 0.0}]}, 'speed.stops[0].dwell_s'),
])
def test_check_gives_a_one_line_error(tmp_path, key, value, message):
    import subprocess
    import sys
    d = short_dict()
    d[key].update(value)
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(d))
    r = subprocess.run([sys.executable, '-m', 'crossing_sim_bridge.cli_sim', 'route', str(path), '--check'],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ''
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and lines[0].startswith('crossing-sim: error:')


PROBES = Path(__file__).resolve().parents[1] / 'benchmarks' / 'routes'


@pytest.mark.parametrize('path', sorted(PROBES.glob('*.yaml')), ids=lambda p: p.stem)
def test_probe_routes_load(path):
    """The probe routes of the real-lines benchmark (benchmarks/routes/) stay valid scenarios."""
    sc = load_scenario(path)
    assert sc.name == path.stem
    assert {c.state for c in sc.crossings} >= {'nominal', 'type1', 'type2'}
    assert {c.orientation for c in sc.crossings} == {'facing', 'trailing'}


@pytest.mark.parametrize('text, message', [
    ('name: x\nroute:\n  points: [[52.0, 5.0], [52.01, 5.0]\n',
     "not valid YAML at line 4, column 1: expected ',' or ']'"),
    ('base: nothere.yaml\nname: x\n', 'base: cannot read scenario'),
])
def test_unreadable_yaml_gives_a_one_line_error(tmp_path, text, message):
    import subprocess
    import sys
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    r = subprocess.run([sys.executable, '-m', 'crossing_sim_bridge.cli_sim', 'route', str(path), '--check'],
                       capture_output=True, text=True, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and message in lines[0], r.stderr
