"""tacho_node over real DDS: simulated (params file), gpiod and nidaqmx (fake drivers), stand-still,
bad parameters. The four runs share one DDS domain, separated by namespaces, and run in parallel."""
import math
import os
from pathlib import Path

import pytest

from aba_msgs.msg import Tacho
from acq_ros import Collector, assert_nonsense_exits, start_node, stop_node
from aba_acquisition.msg_conv import stamp_to_ns
from test_accel_sources import install_fake_nidaqmx
from test_tacho_sources import install_fake_gpiod

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'tacho.yaml'
DPP = math.pi * 0.92 / 100


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    fakes = tmp_path_factory.mktemp('fakes')
    install_fake_nidaqmx(fakes)
    install_fake_gpiod(fakes)
    env = {'PYTHONPATH': f"{fakes}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    specs = {
        'sim': dict(params={'sim_profile_times_s': [0.0], 'sim_profile_speeds_mps': [20.0]},
                    params_file=CONFIG),
        'gpio': dict(params={'source': 'gpiod', 'gpio_line_a': 3, 'gpio_line_b': 4},
                     env=env | {'FAKE_GPIOD_PULSE_HZ': '500', 'FAKE_GPIOD_DIRECTION': '-1'}),
        'daq': dict(params={'source': 'nidaqmx', 'daq_two_phase': False, 'direction': 'reverse'},
                    env=env | {'FAKE_NIDAQMX_PULSE_HZ': '1000'}),
        # 10 m/s held for 8 s (long enough for the node to come up and be discovered on a loaded
        # machine), then a ramp to stand-still over 4 s
        'stop': dict(params={'sim_profile_times_s': [0.0, 8.0, 12.0], 'sim_profile_speeds_mps': [10.0, 10.0, 0.0],
                             'standstill_timeout_s': 0.5}),
    }
    col = Collector({f'/{ns}/tacho': Tacho for ns in specs})
    procs = {ns: start_node('tacho_node', namespace=f'/{ns}', **spec) for ns, spec in specs.items()}
    try:
        for ns, proc in procs.items():
            assert len(col.wait_count(f'/{ns}/tacho', 75, 40.0, proc)) >= 75, stop_node(proc)
        # the ramp to stand-still: wait until the speed has dropped to 0 after pulses, and 2 more
        assert col.wait_for(lambda: sum(m.pulses > 0 and m.speed_mps == 0.0 for m in col.get('/stop/tacho')) > 2,
                            40.0, procs['stop'])
        yield {ns: col.get(f'/{ns}/tacho') for ns in specs}
    finally:
        results = {ns: stop_node(p) for ns, p in procs.items()}
        col.close()
    for ns, (rc, err) in results.items():
        assert rc == 0, (ns, err)


def moving(msgs):
    return [m for m in msgs if m.pulses > 0]


def test_simulated_speed_distance_and_metadata(runs):
    msgs = moving(runs['sim'])
    assert len(msgs) > 30
    last = msgs[-1]
    assert last.pulses_per_revolution == 100 and last.wheel_diameter_m == 0.92
    assert last.direction == Tacho.DIRECTION_FORWARD and last.header.frame_id == 'tacho'
    assert last.speed_mps == pytest.approx(20.0, rel=0.01)
    assert last.distance_m == pytest.approx(last.pulses * DPP)
    # distance grows at the speed between two messages one second apart (stamps = pulse times)
    first = msgs[-51]
    dt_s = (stamp_to_ns(last.header.stamp) - stamp_to_ns(first.header.stamp)) / 1e9
    assert (last.distance_m - first.distance_m) / dt_s == pytest.approx(20.0, rel=0.01)
    assert all(b.pulses >= a.pulses for a, b in zip(msgs, msgs[1:]))


def test_gpiod_quadrature_reverse(runs):
    msgs = moving(runs['gpio'])
    last = msgs[-1]
    assert last.direction == Tacho.DIRECTION_REVERSE
    assert last.distance_m == pytest.approx(-last.pulses * DPP)
    assert last.speed_mps == pytest.approx(500 * DPP, rel=0.02)


def test_nidaqmx_counter_single_phase_configured_direction(runs):
    msgs = moving(runs['daq'])
    last = msgs[-1]
    assert last.direction == Tacho.DIRECTION_REVERSE and last.distance_m < 0
    assert last.speed_mps == pytest.approx(1000 * DPP, rel=0.1)


def test_standstill_gives_zero_speed_and_constant_distance(runs):
    msgs = runs['stop']
    total = 10.0 * 8.0 + 10.0 * 4.0 / 2  # integral of the hold and of the ramp 10 -> 0 m/s over 4 s
    final = msgs[-1]
    assert final.speed_mps == 0.0
    assert final.distance_m == pytest.approx(total, abs=2 * DPP)
    assert msgs[-2].distance_m == final.distance_m
    assert max(m.speed_mps for m in msgs) == pytest.approx(10.0, rel=0.02)   # received during the hold


NONSENSE = [
    ({'pulses_per_revolution': 0}, "'pulses_per_revolution'"),
    ({'wheel_diameter_m': -0.9}, "'wheel_diameter_m'"),
    ({'direction': 'sideways'}, "'direction'"),
    ({'sim_profile_times_s': [1.0]}, 'profile times must start at 0'),
    ({'source': 'gpiod'}, 'gpiod'),
    ({'wheel_diameter_m': 1}, 'wheel_diameter_m'),
]


def test_nonsense_parameters_exit_non_zero():
    """Each bad parameter set stops the node at start-up with exit code 2 and a clear line."""
    assert_nonsense_exits('tacho_node', NONSENSE)
