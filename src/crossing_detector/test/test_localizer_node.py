"""System test over DDS: `localizer_node` as a subprocess with a register file; this process
publishes a synthetic run (AbaBlock, Tacho, NavSatFix, TwistStamped) and receives the passages."""
import collections
import dataclasses
import subprocess
import threading
import time

import pytest
import rclpy
import rclpy.duration
from aba_msgs.msg import AbaBlock, CrossingPassage, Tacho
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import NavSatFix

from aba_acquisition.qos import EVENT_QOS, STREAM_QOS
from crossing_detector.localizer import Localizer
from crossing_detector.localizer_input import handle
from crossing_detector.localizer_sim import T0_NS, SimulatedRun, SimConfig, SimCrossing, feed, to_message
from crossing_detector.passage_conv import passage_from_msg
from crossing_detector.register import Register, write_csv
from node_process import stop_node

SPEEDUP = 4.0          # publish the run this many times faster than real time (2 cores, shared)
ROUTE = SimConfig(segments=((700.0, 0.0),), speed_mps=15.0, accel_mps2=1.5,
                  crossings=(SimCrossing(180.0, True, 'left'), SimCrossing(420.0, False, 'right')),
                  start_s_m=20.0, end_s_m=560.0, stop_s=2.0, seed=21)
TOPICS = {'aba': ('aba/raw', AbaBlock), 'tacho': ('tacho', Tacho), 'fix': ('gps/fix', NavSatFix),
          'vel': ('gps/vel', TwistStamped)}


def wait_for(predicate, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f'timed out waiting for {what}')
        time.sleep(0.02)


@pytest.fixture
def ros():
    rclpy.init()
    node = rclpy.create_node('localizer_test_driver')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    yield node
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
    thread.join(timeout=5)


def start_node(register_path, *extra):
    return subprocess.Popen(['localizer_node', '--ros-args', '-p', f'register_path:={register_path}',
                             '-p', 'run_id:=node-test', *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_node_publishes_aligned_passages_over_dds(ros, tmp_path):
    # one block lost right after X01's first impact: that window is flagged, the others complete
    first = SimulatedRun(ROUTE).truth[0]
    lost = int((first.stamp_ns - T0_NS) * 1e-9 * ROUTE.fs_hz // ROUTE.block_samples) + 1
    sc = SimulatedRun(dataclasses.replace(ROUTE, gaps=(lost,)))
    register = tmp_path / 'crossings.csv'
    write_csv(sc.crossings, register)
    received, diagnostics = [], {}
    lock = threading.Lock()

    def on_passage(msg):
        with lock:
            received.append(passage_from_msg(msg))

    def on_diag(msg):
        with lock:
            for s in msg.status:
                if s.name.startswith('localizer_node: '):
                    diagnostics[s.name] = (s.level[0] if isinstance(s.level, bytes) else s.level,
                                           {kv.key: kv.value for kv in s.values})

    ros.create_subscription(CrossingPassage, 'crossings/passage', on_passage, EVENT_QOS)
    ros.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 50)
    pubs = {kind: ros.create_publisher(cls, topic, STREAM_QOS) for kind, (topic, cls) in TOPICS.items()}
    proc = start_node(register)
    try:
        wait_for(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()) or proc.poll() is not None,
                 60.0, 'localizer_node to subscribe')
        assert proc.poll() is None, stop_node(proc)
        wait_for(lambda: ros.count_publishers('/crossings/passage') >= 1, 30.0, 'passage publisher')
        start = time.monotonic()
        for ev, avail_s in timed_events(sc):
            delay = start + avail_s / SPEEDUP - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            kind, msg = to_message(ev)
            pubs[kind].publish(msg)
        wait_for(lambda: len(received) >= len(sc.truth), 30.0, f'{len(sc.truth)} passages')
        wait_for(lambda: diagnostics.get('localizer_node: passages', (0, {}))[1].get('passages') == str(len(sc.truth)),
                 10.0, 'diagnostics with the passage count')
        sent = collections.Counter(ev[0] if ev[0] != 'block' else 'aba' for ev in sc.events())
        wait_for(lambda: all(diagnostics['localizer_node: passages'][1].get(f'inputs_{k}') == str(n)
                             for k, n in sent.items()), 10.0,
                 f'diagnostics counting the inputs {dict(sent)}: {diagnostics}')
    finally:
        log = stop_node(proc)
    assert len(received) == len(sc.truth) == 8, log
    got = sorted((p.crossing_id, p.direction, p.wheel, p.channel_name) for p in received)
    assert got == sorted((t.crossing_id, t.direction, t.wheel, t.channel_name) for t in sc.truth)
    flagged = [(p.crossing_id, p.channel_name, p.direction) for p in received if not p.complete]
    assert flagged == [(first.crossing_id, first.channel_name, first.direction)], log
    for p in received:
        assert p.complete or p.flags == ['missing_samples'], (p.crossing_id, p.flags, log)
        assert p.run_id == 'node-test' and p.crossing_type == '54E1-1:9'
        t = next(t for t in sc.truth if (t.crossing_id, t.channel_name, t.direction)
                 == (p.crossing_id, p.channel_name, p.direction))
        i = [c.id for c in sc.crossings].index(p.crossing_id)
        true_past = sc.motion_sign((t.stamp_ns - T0_NS) * 1e-9) * (t.impact_s_m - ROUTE.crossings[i].s_m)
        assert abs(sc.wheel_distance_past_nose(p.crossing_id, p.channel_name, p.stamp_ns) - true_past) < 0.05
    # the node runs the same core as the batch path: the same impact samples
    core = feed(Localizer(Register(sc.crossings)), sc.events())
    key = lambda p: (p.crossing_id, p.direction, p.channel_name)  # noqa: E731
    core_impacts = {key(p): p.first_sample_index + p.impact_index for p in core}
    for p in received:
        assert abs(p.first_sample_index + p.impact_index - core_impacts[key(p)]) <= 2
    level, values = diagnostics['localizer_node: position']
    assert level == 0 and values['initialized'] == 'True', diagnostics
    assert diagnostics['localizer_node: register'][1]['crossings'] == '2'


def timed_events(sc: SimulatedRun):
    """Events with the time they become available in the run [s] (blocks after their last sample)."""
    for ev in sc.events():
        if ev[0] == 'block':
            b = ev[1]
            yield ev, (b.end_sample_index / b.sample_rate_hz)
        else:
            yield ev, (ev[1] - T0_NS) * 1e-9


def test_node_refuses_a_bad_register(tmp_path):
    bad = tmp_path / 'bad.csv'
    bad.write_text('id,type,lat,lon,heading_deg,nose_side\nX,t,200,4,0,left\n')
    proc = start_node(bad)
    try:
        rc = proc.wait(timeout=60)
    finally:
        out = stop_node(proc)
    assert rc != 0
    assert 'no valid crossing' in out and 'line 2' in out


def test_node_rejects_a_bad_parameter(tmp_path):
    reg = tmp_path / 'ok.csv'
    write_csv(SimulatedRun(ROUTE).crossings, reg)
    proc = start_node(reg, '-p', 'window_after_m:=-1.0')
    try:
        rc = proc.wait(timeout=60)
    finally:
        out = stop_node(proc)
    assert rc != 0 and 'window_after_m' in out


def test_stopping_the_node_publishes_the_passages_still_queued(ros, tmp_path):
    """The run ends right after X01: its passages are still in the stamp-order queue when the
    node gets SIGINT; it publishes them before it exits (the batch path's flush, live)."""
    sc = SimulatedRun(ROUTE)
    timed = list(timed_events(sc))
    messages = [to_message(ev) for ev, _ in timed]
    core = Localizer(Register(sc.crossings))      # through the node's own message reads
    cut = next(i for i, (kind, msg) in enumerate(messages) if handle(core, kind, msg))
    messages = messages[:cut]                     # up to the input that would release X01
    ref = Localizer(Register(sc.crossings))
    assert [p for kind, msg in messages for p in handle(ref, kind, msg)] == []
    held = ref.flush()                            # what the end of input gives
    assert [p.crossing_id for p in held] == ['X01', 'X01']
    register = tmp_path / 'crossings.csv'
    write_csv(sc.crossings, register)
    received = []
    ros.create_subscription(CrossingPassage, 'crossings/passage', lambda m: received.append(passage_from_msg(m)),
                            EVENT_QOS)
    pubs = {kind: ros.create_publisher(cls, topic, STREAM_QOS) for kind, (topic, cls) in TOPICS.items()}
    proc = start_node(register)
    try:
        wait_for(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()) or proc.poll() is not None,
                 60.0, 'localizer_node to subscribe')
        wait_for(lambda: ros.count_publishers('/crossings/passage') >= 1, 30.0, 'passage publisher')
        start = time.monotonic()         # paced: STREAM_QOS keeps the last 200 messages per topic
        for (kind, msg), (_, avail_s) in zip(messages, timed):
            delay = start + avail_s / SPEEDUP - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            pubs[kind].publish(msg)
        for pub in pubs.values():
            assert pub.wait_for_all_acked(rclpy.duration.Duration(seconds=30))
        time.sleep(1.0)
        assert received == []            # held in the queue: no later input on every stream yet
    finally:
        log = stop_node(proc)
    assert proc.returncode == 0, log
    wait_for(lambda: len(received) == 2, 10.0, 'the two flushed passages')
    assert 'stopping: 2 passages flushed' in log
    for p, q in zip(sorted(received, key=lambda p: p.channel_name), sorted(held, key=lambda p: p.channel_name)):
        assert (p.crossing_id, p.channel_name, p.first_sample_index, p.impact_index, p.complete) == \
               (q.crossing_id, q.channel_name, q.first_sample_index, q.impact_index, q.complete)
