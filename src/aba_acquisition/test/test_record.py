"""aba-record as a real subprocess on real topics: bags read back by rosbags and mcap-ros2-support,
SIGKILL, disk-space guard, option errors."""
import signal
import subprocess
import time
import warnings

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from aba_acquisition import bag
from aba_acquisition.bag.block_index import BLOCK_INDEX_NAME, parse_index
from aba_acquisition.msg_conv import block_to_msg, ns_to_stamp
from aba_acquisition.qos import EVENT_QOS, STREAM_QOS
from test_bag import make_block

RECORDING = 'aba_record: recording'


class Ros:
    """A node on a private rclpy context (other tests in this process may use their own)."""

    def __init__(self) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('bag_test', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.diagnostics: dict[str, tuple[int, str, dict]] = {}
        from diagnostic_msgs.msg import DiagnosticArray
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 100)

    def _on_diag(self, msg) -> None:
        for s in msg.status:
            self.diagnostics[s.name] = (s.level[0], s.message, {kv.key: kv.value for kv in s.values})

    def spin_until(self, predicate, timeout_s: float = 20.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def written(self) -> int:
        entry = self.diagnostics.get(RECORDING)
        return int(entry[2]['written']) if entry else -1

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def ros():
    r = Ros()
    yield r
    r.close()


def start_recorder(*args):
    return subprocess.Popen(['aba-record', *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop(proc, sig=signal.SIGINT, timeout_s=20.0) -> str:
    if proc.poll() is None:
        proc.send_signal(sig)
    out, _ = proc.communicate(timeout=timeout_s)
    return out


def publishers(ros):
    from aba_msgs.msg import AbaBlock, CrossingAssessment, Tacho
    from sensor_msgs.msg import NavSatFix
    return {'aba/raw': ros.node.create_publisher(AbaBlock, 'aba/raw', STREAM_QOS),
            'tacho': ros.node.create_publisher(Tacho, 'tacho', STREAM_QOS),
            'gps/fix': ros.node.create_publisher(NavSatFix, 'gps/fix', STREAM_QOS),
            'crossings/assessment': ros.node.create_publisher(CrossingAssessment, 'crossings/assessment',
                                                              EVENT_QOS)}


def test_recorded_bag_is_decoded_by_rosbags_and_mcap_ros2(ros, tmp_path):
    from aba_msgs.msg import CrossingAssessment, Tacho
    from sensor_msgs.msg import NavSatFix
    out = tmp_path / 'run'
    params = tmp_path / 'rec.yaml'
    params.write_text('aba_record:\n  ros__parameters:\n    block_chunk_size_kb: 110\n'   # 1 block per ABA chunk
                      '    block_compression: lz4\n')
    proc = start_recorder('-o', str(out), '--coach', 'coach-7', '--run-id', 'r42', '--split-size-mb', '0.5',
                          '--chunk-size-kb', '256', '--params-file', str(params))
    try:
        pubs = publishers(ros)
        assert ros.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values())), \
            'recorder did not subscribe'
        n = 12
        for i in range(n):
            pubs['aba/raw'].publish(block_to_msg(make_block(i)))     # 8 x 3200 = 25,600 floats
            pubs['tacho'].publish(Tacho(pulses=i, distance_m=0.25 * i, speed_mps=20.0))
            fix = NavSatFix(latitude=52.0, longitude=4.0 + i * 1e-5)
            fix.header.stamp = ns_to_stamp(1_700_000_000_000_000_000 + i)
            pubs['gps/fix'].publish(fix)
            ros.executor.spin_once(timeout_sec=0.01)
        pubs['crossings/assessment'].publish(CrossingAssessment(crossing_id='X1', sawp_band1=[1.5, 2.5],
                                                                band1_hz=[230.0, 350.0]))
        assert ros.spin_until(lambda: ros.written() >= 3 * n + 1, 30), ros.diagnostics.get(RECORDING)
    finally:
        log = stop(proc)
    assert proc.returncode == 0, log
    assert (out / 'metadata.yaml').exists() and len(bag.bag_files(out)) >= 2, log   # split by size

    counts = {}
    with AnyReader([out], default_typestore=bag.typestore()) as reader:
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            if connection.topic == '/aba/raw':
                np.testing.assert_array_equal(msg.data, make_block(msg.sequence).data.ravel())
            elif connection.topic == '/crossings/assessment':
                assert msg.crossing_id == 'X1' and list(msg.sawp_band1) == [1.5, 2.5]
    assert {t: counts.get(t) for t in ('/aba/raw', '/tacho', '/gps/fix', '/crossings/assessment')} == \
        {'/aba/raw': n, '/tacho': n, '/gps/fix': n, '/crossings/assessment': 1}

    mcap_counts, run, indexes, compressions = {}, None, [], set()
    for file in bag.bag_files(out):
        with open(file, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            records = list(reader.iter_metadata())
            run = run or {m.name: m.metadata for m in records}['aba_run']
            found = [parse_index(m.metadata) for m in records if m.name == BLOCK_INDEX_NAME]
            indexes += found
            compressions |= {(c.chunk_start_offset in {i.chunk_offset for i in found}, c.compression)
                             for c in reader.get_summary().chunk_indexes}
            for _, channel, _message, msg in reader.iter_decoded_messages():
                mcap_counts[channel.topic] = mcap_counts.get(channel.topic, 0) + 1
                if channel.topic == '/aba/raw':
                    assert len(msg.data) == 25600 and msg.channels[7].name == 'a4_right_z'
                elif channel.topic == '/gps/fix':
                    assert msg.header.stamp.sec == 1_700_000_000
    assert mcap_counts == counts
    # every block in an ABA chunk of its own of at most 110 kB, listed by that chunk's index record
    assert sum(len(i.headers) for i in indexes) == n and max(len(i.headers) for i in indexes) == 1
    assert compressions == {(True, 'lz4'), (False, 'zstd')}      # block_compression, compression (default)
    assert run['coach'] == 'coach-7' and run['run_id'] == 'r42' and run['software_version']


def test_recorder_killed_with_sigkill_is_readable_up_to_last_chunk(ros, tmp_path):
    out = tmp_path / 'killed'
    proc = start_recorder('-o', str(out), '--topics', 'aba/raw', '--chunk-size-kb', '64')
    try:
        pub = publishers(ros)['aba/raw']
        assert ros.spin_until(lambda: pub.get_subscription_count() >= 1)
        for i in range(30):
            pub.publish(block_to_msg(make_block(i)))
            ros.executor.spin_once(timeout_sec=0.01)
        assert ros.spin_until(lambda: ros.written() >= 30, 30), ros.diagnostics.get(RECORDING)
    finally:
        stop(proc, signal.SIGKILL)
    assert not (out / 'metadata.yaml').exists()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        sequences = [bag.decode(m.msgtype, m.cdr).sequence for m in bag.read_messages(out)]
    assert any(issubclass(w.category, bag.TruncatedBagWarning) for w in caught)
    # a block is larger than a chunk, so every block the writer had taken was on disk
    assert sequences == list(range(30))


def test_disk_space_guard_refuses_to_record_and_exits_non_zero(tmp_path):
    out = tmp_path / 'full'
    proc = subprocess.run(['aba-record', '-o', str(out), '--topics', 'tacho', '--min-free-disk-mb', '1e12'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and 'not recording' in lines[0] and 'free disk space' in lines[0], proc.stderr
    assert not out.exists()     # no empty bag left behind to block the next run's name


def test_bad_options_fail_clearly(tmp_path):
    assert subprocess.run(['aba-record', '--compression', 'gzip'], capture_output=True).returncode == 2
    params = tmp_path / 'p.yaml'
    params.write_text('aba_record:\n  ros__parameters:\n    split_size_mb: -5.0\n')
    r = subprocess.run(['aba-record', '-o', str(tmp_path / 'x'), '--params-file', str(params)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and 'split_size_mb' in r.stderr


def test_command_line_options_become_parameter_overrides_and_ros_args_pass_through():
    """Every option given (and only those) overrides its parameter of the same name; --params-file
    and --ros-args go to the node."""
    from aba_acquisition.record_node import parse_args
    overrides, ros_args = parse_args(['-o', 'run', '--block-chunk-size-kb', '64', '--chunk-size-kb', '512',
                                      '--block-compression', 'zstd', '--params-file', 'p.yaml',
                                      '--ros-args', '-p', 'coach:=c1'])
    assert overrides == {'output': 'run', 'block_chunk_size_kb': 64, 'chunk_size_kb': 512, 'block_compression': 'zstd'}
    assert ros_args == ['--ros-args', '-p', 'coach:=c1', '--params-file', 'p.yaml']
