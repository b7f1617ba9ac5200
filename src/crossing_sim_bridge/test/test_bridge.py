"""sim_bridge_node in its own process, a subscriber here: contiguous blocks, GPS and tacho consistent
with the speed profile, the truth where the impacts are, the same samples as `crossing-sim route`
writes to a bag, real-time pacing, idle mode and clear start-up errors."""
import json
import math
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.node import Node

from aba_acquisition.bag import decode, read_messages
from aba_acquisition.msg_conv import block_from_msg, stamp_to_ns
from aba_acquisition.qos import STREAM_QOS
from aba_msgs.msg import AbaBlock, Tacho
from crossing_sim_bridge.scenario import load_scenario
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import NavSatFix

CONFIG = Path(__file__).resolve().parents[1] / 'config'
SHORT = CONFIG / 'scenario_short.yaml'
CACHE = Path('/tmp/aba-crossing-test-passages')   # shared with test_coach_run


class Collector:
    """Subscribes to the bridge's four topics and keeps what arrives."""

    def __init__(self, name: str) -> None:
        self.node = Node(name)
        self.aba: list = []
        self.fix: list = []
        self.vel: list = []
        self.tacho: list = []
        self.aba_wall: list = []
        self.node.create_subscription(AbaBlock, 'aba/raw', self._on_aba, STREAM_QOS)
        self.node.create_subscription(NavSatFix, 'gps/fix', self.fix.append, STREAM_QOS)
        self.node.create_subscription(TwistStamped, 'gps/vel', self.vel.append, STREAM_QOS)
        self.node.create_subscription(Tacho, 'tacho', self.tacho.append, STREAM_QOS)

    def _on_aba(self, msg) -> None:
        self.aba.append(block_from_msg(msg))
        self.aba_wall.append(time.monotonic())

    def spin_until(self, done, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while not done() and time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.05)
        assert done(), 'timed out'


def start_bridge(*params: str) -> subprocess.Popen:
    args = ['sim_bridge_node', '--ros-args', '--params-file', str(CONFIG / 'bridge.yaml'),
            '-p', f'cache_dir:={CACHE}']
    for p in params:
        args += ['-p', p]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


@pytest.fixture(scope='module')
def ros():
    rclpy.init()
    yield
    rclpy.shutdown()


@pytest.fixture(scope='module')
def live(ros, tmp_path_factory):
    out = tmp_path_factory.mktemp('live')
    sub = Collector('bridge_test_live')
    proc = start_bridge(f'scenario:={SHORT}', 'rate:=0.0', f'truth_path:={out / "truth.json"}',
                        f'register_path:={out / "register.csv"}')
    try:
        sub.spin_until(lambda: proc.poll() is not None, 240.0)
        output = proc.stdout.read()
        assert proc.returncode == 0, output
        truth = json.loads((out / 'truth.json').read_text())
        sub.spin_until(lambda: len(sub.aba) >= truth['n_blocks'], 10.0)
    finally:
        if proc.poll() is None:
            proc.kill()
    sub.node.destroy_node()
    return {'sub': sub, 'truth': truth, 'dir': out, 'output': output}


def test_blocks_arrive_contiguous_and_complete(live):
    sub, truth = live['sub'], live['truth']
    assert len(sub.aba) == truth['n_blocks']
    n = truth['block_samples']
    assert [b.sequence for b in sub.aba] == list(range(truth['n_blocks']))
    assert [b.first_sample_index for b in sub.aba] == [k * n for k in range(truth['n_blocks'])]
    assert all(b.n_samples == n for b in sub.aba)
    assert [c.name for c in sub.aba[0].channels] == [c['name'] for c in truth['channels']]
    assert all(b.stamp_ns == truth['start_time_ns'] + round(b.first_sample_index * 1e9 / truth['sample_rate_hz'])
               for b in sub.aba)
    assert 'scenario complete' in live['output']


def test_gps_and_tacho_follow_the_speed_profile(live):
    sub = live['sub']
    sc = load_scenario(SHORT)
    assert len(sub.fix) == int(sc.duration_s * sc.gps.rate_hz) + 1
    no_fix = [f for f in sub.fix if f.status.status == -1]
    assert len(no_fix) == round(sc.gps.outages[0][1] * sc.gps.rate_hz)
    assert all(math.isnan(f.latitude) for f in no_fix)
    assert len(sub.vel) == len(sub.fix) - len(no_fix)
    for v in sub.vel:
        t = (stamp_to_ns(v.header.stamp) - sc.start_time_ns) / 1e9
        speed = math.hypot(v.twist.linear.x, v.twist.linear.y)
        assert speed == pytest.approx(float(sc.kinematics.state(t)[1]), abs=0.3)
    assert len(sub.tacho) == int(sc.duration_s * sc.tacho.rate_hz)
    scale = 1.0 / (1.0 + sc.coach.wheel_diameter_error)
    pulse_m = math.pi * sc.coach.wheel_diameter_m / sc.tacho.pulses_per_revolution
    for m in sub.tacho[5:]:
        t = (stamp_to_ns(m.header.stamp) - sc.start_time_ns) / 1e9
        p, v = (float(x) for x in sc.kinematics.state(t))
        assert m.distance_m == pytest.approx(p * scale, abs=pulse_m)
        assert m.speed_mps == pytest.approx(v * scale, rel=0.01)
        assert m.pulses_per_revolution == sc.tacho.pulses_per_revolution
    pulses = [m.pulses for m in sub.tacho]
    assert pulses == sorted(pulses)


def test_truth_points_at_the_impacts_on_the_nose_side_channels(live):
    sub, truth = live['sub'], live['truth']
    data = np.concatenate([b.data for b in sub.aba], axis=1)
    names = [c['name'] for c in truth['channels']]
    fs = truth['sample_rate_hz']
    half = int(0.05 * fs)
    assert len(truth['impacts']) == 6
    for imp in truth['impacts']:
        k = imp['sample_index']
        ch = names.index(next(n for n in imp['channels'] if n.endswith('_z')))
        other = names.index(f"a{imp['axle']}_{'right' if imp['side'] == 'left' else 'left'}_z")
        win = data[:, k - half:k + half]
        assert np.max(np.abs(win[ch])) > 2.0 * np.max(np.abs(win[other])), imp['crossing_id']
        peak = int(np.argmax(np.abs(win[ch]))) - half
        assert abs(peak) < 0.02 * fs, (imp['crossing_id'], peak)     # the ABA peak within 20 ms


def test_register_written_at_start(live):
    from crossing_detector.register import load_register
    reg = load_register(live['dir'] / 'register.csv')
    assert [c.id for c in reg.crossings] == [c['id'] for c in live['truth']['crossings']]


def test_bag_from_crossing_sim_route_has_the_same_messages(live, tmp_path):
    bag = tmp_path / 'short.mcap'
    res = subprocess.run(['crossing-sim', 'route', str(SHORT), '--bag', str(bag), '--truth', str(tmp_path / 't.json'),
                          '--cache-dir', str(CACHE)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    sub = live['sub']
    blocks = [block_from_msg(decode(m.msgtype, m.cdr)) for m in read_messages(bag, ['aba/raw'])]
    assert len(blocks) == len(sub.aba)
    for a, b in zip(blocks, sub.aba):
        assert (a.sequence, a.first_sample_index, a.stamp_ns) == (b.sequence, b.first_sample_index, b.stamp_ns)
        assert np.array_equal(a.data, b.data)
    fixes = [decode(m.msgtype, m.cdr) for m in read_messages(bag, ['gps/fix'])]
    assert [stamp_to_ns(f.header.stamp) for f in fixes] == [stamp_to_ns(f.header.stamp) for f in sub.fix]
    assert np.array_equal(np.array([f.latitude for f in fixes]), np.array([f.latitude for f in sub.fix]),
                          equal_nan=True)
    tachos = [decode(m.msgtype, m.cdr) for m in read_messages(bag, ['tacho'])]
    assert [(t.pulses, t.distance_m) for t in tachos] == [(t.pulses, t.distance_m) for t in sub.tacho]
    # log time: when the reading is available; an ABA block's after its last sample
    first = next(read_messages(bag, ['aba/raw']))
    assert first.log_time_ns == blocks[0].stamp_ns + round(blocks[0].n_samples * 1e9 / blocks[0].sample_rate_hz)
    bag_truth = json.loads((tmp_path / 't.json').read_text())
    assert bag_truth['impacts'] == live['truth']['impacts']


def test_real_time_pacing_and_idle_at_the_end(ros, tmp_path):
    d = yaml.safe_load(SHORT.read_text())
    d['route']['end_m'] = 40.0
    d['crossings'] = []
    for span in ('outages', 'jumps'):     # the short route's GPS events lie beyond a 40 m run
        d.get('gps', {}).pop(span, None)
    scenario = tmp_path / 'mini.yaml'
    scenario.write_text(yaml.safe_dump(d))
    rate = 2.0
    sub = Collector('bridge_test_rt')
    proc = start_bridge(f'scenario:={scenario}', f'rate:={rate}', 'on_end:=idle')
    try:
        n_blocks = int(load_scenario(scenario).duration_s * 25600) // 1280
        sub.spin_until(lambda: len(sub.aba) >= n_blocks, 60.0)
        wall = sub.aba_wall[-1] - sub.aba_wall[0]
        sim = (sub.aba[-1].stamp_ns - sub.aba[0].stamp_ns) / 1e9
        assert wall == pytest.approx(sim / rate, rel=0.3)
        with pytest.raises(subprocess.TimeoutExpired):
            proc.wait(timeout=1.0)                    # idle at the end, not exited
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=15) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        sub.node.destroy_node()


@pytest.mark.parametrize('params, expected', [
    (["scenario:=''"], "parameter 'scenario'"),
    (['rate:=-1.0'], "parameter 'rate'"),
    (['on_end:=explode'], "parameter 'on_end'"),
])
def test_bad_parameters_stop_the_node(params, expected):
    proc = start_bridge(f'scenario:={SHORT}', *params)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 2 and expected in out


def test_bad_scenario_stops_node_and_tool(tmp_path):
    d = yaml.safe_load(SHORT.read_text())
    d['crossings'][1]['state'] = 'cracked'
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(d))
    proc = start_bridge(f'scenario:={bad}')
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 2 and "crossings[1].state: unknown crossing state 'cracked'" in out
    res = subprocess.run(['crossing-sim', 'route', str(bad), '--bag', str(tmp_path / 'x.mcap')],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and 'cracked' in res.stderr
    assert not (tmp_path / 'x.mcap').exists()
    (tmp_path / 'taken.mcap').write_bytes(b'')
    res = subprocess.run(['crossing-sim', 'route', str(SHORT), '--bag', str(tmp_path / 'taken.mcap')],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and 'exists already' in res.stderr
