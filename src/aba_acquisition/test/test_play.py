"""aba-play as a real subprocess: every message with its original stamp, rate, range, truncation, loop."""
import signal
import subprocess
import time

import pytest

from aba_acquisition import bag
from aba_acquisition.msg_conv import stamp_to_ns
from aba_acquisition.cli_play import paced
from aba_acquisition.qos import STREAM_QOS
from test_bag import BLOCK_NS, T0, write_run
from test_record import Ros

N_BLOCKS = 16   # 2 s of bag time


@pytest.fixture
def ros():
    r = Ros()
    yield r
    r.close()


@pytest.fixture(scope='module')
def run_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('play') / 'run'
    write_run(path, n_blocks=N_BLOCKS, chunk_size=200_000)
    return path


class Listener:
    def __init__(self, ros):
        from aba_msgs.msg import AbaBlock, Tacho
        self.blocks, self.tacho, self.arrival = [], [], []
        ros.node.create_subscription(AbaBlock, 'aba/raw', self._on_block, STREAM_QOS)
        ros.node.create_subscription(Tacho, 'tacho', lambda m: self.tacho.append(stamp_to_ns(m.header.stamp)),
                                     STREAM_QOS)

    def _on_block(self, msg):
        self.blocks.append((msg.sequence, stamp_to_ns(msg.header.stamp)))
        self.arrival.append(time.monotonic())


def play(ros, predicate, *args, interrupt=False, timeout_s=30.0):
    """Run aba-play while spinning until `predicate` and the player's exit (or, with
    `interrupt`, SIGINT it once `predicate` holds)."""
    proc = subprocess.Popen(['aba-play', *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        ros.spin_until(predicate if interrupt else (lambda: proc.poll() is not None), timeout_s)
        ros.spin_until(predicate, 2.0)   # messages still in flight when the player exits
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
    return proc.returncode, out


def test_fast_play_delivers_every_message_with_original_stamps(ros, run_bag):
    listener = Listener(ros)
    code, out = play(ros, lambda: len(listener.blocks) >= N_BLOCKS and len(listener.tacho) >= N_BLOCKS,
                     str(run_bag), '--fast', '--wait-for-subscribers', '1', '--topics', 'aba/raw', 'tacho')
    assert code == 0, out
    assert listener.blocks == [(i, T0 + i * BLOCK_NS) for i in range(N_BLOCKS)]
    assert listener.tacho == [1_700_000_000_000_000_007 + i * 1_000_000_000 for i in range(N_BLOCKS)]
    assert '100.0 %' in out   # final progress line


def test_rate_paces_by_log_time_and_range_selects(ros, run_bag):
    listener = Listener(ros)
    # bag seconds [0.5, 1.5] hold blocks 4..12 (1 s of bag time): 0.5 s at --rate 2, against
    # a few ms unpaced (the bound leaves room for a late first message)
    code, out = play(ros, lambda: len(listener.blocks) >= 9, str(run_bag), '--rate', '2', '--start-s', '0.5',
                     '--end-s', '1.5', '--topics', 'aba/raw', '--wait-for-subscribers', '1')
    assert code == 0, out
    assert [s for s, _ in listener.blocks] == list(range(4, 13))
    assert listener.arrival[-1] - listener.arrival[0] >= 0.3


def test_truncated_bag_plays_up_to_last_chunk_with_warning(ros, run_bag, tmp_path):
    data = (run_bag / 'run_0.mcap').read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:int(len(data) * 0.6)])
    expected = [m for m in bag.read_messages(cut) if m.topic == '/aba/raw']   # the complete chunks
    assert 0 < len(expected) < N_BLOCKS
    listener = Listener(ros)
    code, out = play(ros, lambda: len(listener.blocks) >= len(expected), str(cut), '--fast', '--topics',
                     'aba/raw', '--wait-for-subscribers', '1')
    assert code == 0, out
    assert 'truncated' in out and 'WARNING' in out
    assert [s for s, _ in listener.blocks] == list(range(len(expected)))


def test_loop_replays_until_interrupted(ros, run_bag):
    listener = Listener(ros)
    code, out = play(ros, lambda: len(listener.blocks) >= 2 * N_BLOCKS + 1, str(run_bag), '--fast', '--loop',
                     '--topics', 'aba/raw', '--wait-for-subscribers', '1', '--quiet', interrupt=True)
    assert len(listener.blocks) >= 2 * N_BLOCKS + 1
    assert [s for s, _ in listener.blocks[:2 * N_BLOCKS]] == list(range(N_BLOCKS)) * 2
    assert code == 0, out


def test_unknown_topic_and_missing_subscribers_fail_clearly(run_bag):
    r = subprocess.run(['aba-play', str(run_bag), '--topics', 'nope'], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and '/nope' in r.stderr
    r = subprocess.run(['aba-play', str(run_bag), '--wait-for-subscribers', '1', '--wait-timeout-s', '0.5',
                        '--topics', 'tacho'], capture_output=True, text=True, timeout=30)
    assert r.returncode == 3 and 'subscribers' in r.stderr


def test_paced_follows_log_time_scaled_by_rate():
    clock = [100.0]
    slept = []

    def sleep(dt):
        slept.append(dt)
        clock[0] += dt
    msgs = [bag.BagMessage('/t', 'std_msgs/msg/UInt32', T0 + k * 500_000_000, b'') for k in range(4)]
    out = list(paced(msgs, 2.0, clock=lambda: clock[0], sleep=sleep))
    assert out == msgs and slept == pytest.approx([0.25, 0.25, 0.25])
    slept.clear()
    assert list(paced(msgs, None, clock=lambda: clock[0], sleep=sleep)) == msgs and slept == []
