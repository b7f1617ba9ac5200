"""Batch localizer over a real MCAP bag: the same passages as the live core fed the same messages."""
import numpy as np
import pytest

from aba_acquisition.bag import BagWriter
from crossing_detector.batch import localize_bag
from crossing_detector.localizer import Localizer, LocalizerConfig
from crossing_detector.localizer_input import TOPICS, handle, to_record
from crossing_detector.localizer_records import TachoInput, VelocityInput
from crossing_detector.localizer_sim import T0_NS, SimulatedRun, SimConfig, SimCrossing, to_message
from crossing_detector.register import Register
from sim_bag import write_old_layout, write_run_bag

ROUTE = SimConfig(segments=((600.0, 0.0),), speed_mps=15.0, accel_mps2=1.5, out_and_back=False,
                  crossings=(SimCrossing(200.0, True, 'right'), SimCrossing(380.0, False, 'left')),
                  start_s_m=20.0, end_s_m=520.0, seed=31)


def test_bag_replay_gives_the_live_passages(tmp_path):
    sc = SimulatedRun(ROUTE)
    register = Register(sc.crossings)
    live = Localizer(register, LocalizerConfig(run_id='r1'))
    live_passages = []
    bag = tmp_path / 'run.mcap'
    with BagWriter(bag, compression='lz4') as w:
        for ev in sc.events():
            kind, msg = to_message(ev)
            stamp = (ev[1].stamp_ns if kind == 'aba' else ev[1])
            topic, msgtype = TOPICS[kind]
            w.write(topic, msgtype, msg, log_time_ns=max(int(stamp), T0_NS))
            live_passages += handle(live, kind, msg)       # the node's path: rclpy messages
    live_passages += live.flush()
    replay = localize_bag(bag, register, LocalizerConfig(run_id='r1'))
    assert len(live_passages) == len(replay) == 4
    for a, b in zip(live_passages, replay):
        assert (a.crossing_id, a.direction, a.wheel, a.channel_name, a.flags) == \
               (b.crossing_id, b.direction, b.wheel, b.channel_name, b.flags)
        assert a.first_sample_index == b.first_sample_index and a.impact_index == b.impact_index
        assert a.stamp_ns == b.stamp_ns and a.run_id == b.run_id == 'r1'
        np.testing.assert_array_equal(a.aba, b.aba)
        np.testing.assert_allclose(a.distance_m, b.distance_m, atol=1e-6)
        assert a.complete and b.complete


def test_bag_without_a_topic_gives_no_passages(tmp_path):
    sc = SimulatedRun(ROUTE)
    bag = write_run_bag(sc, tmp_path / 'no_tacho.mcap', 'none', kinds=('fix', 'vel'))
    assert localize_bag(bag, Register(sc.crossings)) == []


def test_a_batch_run_freezes_what_was_alive_before_and_still_collects_its_own_garbage(tmp_path):
    """`freeze_long_lived`: after a batch run the objects alive before it are frozen (the full
    collections no longer walk them), and garbage cycles made afterwards are still collected."""
    import gc
    import weakref

    class Node:
        pass

    sc = SimulatedRun(ROUTE)
    bag = write_run_bag(sc, tmp_path / 'run.mcap', 'none', kinds=('tacho', 'fix', 'vel'))
    localize_bag(bag, Register(sc.crossings))
    assert gc.get_freeze_count() > 10_000              # the imported modules' objects, at least
    a, b = Node(), Node()
    a.other, b.other = b, a                             # a cycle, unreachable below
    gone = weakref.ref(a)
    del a, b
    gc.collect()
    assert gone() is None


@pytest.mark.parametrize('layout', ['new', 'old'])
def test_batch_decoding_equals_the_rosbags_decoder(tmp_path, layout):
    """Every record `iter_bag_inputs` gives (input records, lazy ABA blocks) equals the one
    `localizer_input.to_record` makes of the full rosbags decode, also when the layout changes mid-bag (another
    frame id, another channel set) and for unknown covariance, no fix, non-finite velocity; in a bag
    of the new layout (blocks from their index records) and of the old one (blocks from their bytes)."""
    from aba_acquisition.bag import decode, normalize_topic, read_messages
    from aba_acquisition.channels import Block, ChannelInfo
    from aba_acquisition.msg_conv import block_from_msg, block_to_msg
    from crossing_detector.batch import LazyBlock, iter_bag_inputs
    from sensor_msgs.msg import NavSatFix
    from geometry_msgs.msg import TwistStamped
    from aba_msgs.msg import Tacho
    rng = np.random.default_rng(3)
    chans = [tuple(ChannelInfo(name=f'a{k}_{s}_z', axle=k, side=s, axis='vertical', offset_from_gps_m=1.25 * k)
                   for k in (1, 2) for s in ('left', 'right')[:n]) for n in (2, 1)]
    bag = tmp_path / 'mixed.mcap'
    with BagWriter(bag, compression='zstd') as w:
        for i in range(60):
            t = T0_NS + i * 50_000_000
            ch = chans[0] if i < 40 else chans[1]
            blk = Block(sequence=i, first_sample_index=i * 64, sample_rate_hz=25600.0, stamp_ns=t, channels=ch,
                        data=rng.normal(0, 300 if i == 7 else 5, (len(ch), 64)).astype(np.float32))
            w.write(*TOPICS['aba'], block_to_msg(blk, frame_id='aba' if i < 20 else 'daq_frame_long'), t)
            tm = Tacho(distance_m=0.3 * i, speed_mps=6.0, direction=1 if i % 9 else -1, pulses=i)
            tm.header.stamp.sec, tm.header.stamp.nanosec = divmod(t, 1_000_000_000)
            tm.header.frame_id = 'tacho' if i % 2 else 'odo'
            w.write(*TOPICS['tacho'], tm, t)
            fx = NavSatFix(latitude=52.0 + 1e-6 * i, longitude=5.1, position_covariance_type=i % 3)
            fx.position_covariance = [float(v) for v in rng.uniform(0, 4, 9)]
            fx.status.status = -1 if i % 11 == 0 else 0
            fx.header.stamp = tm.header.stamp
            w.write(*TOPICS['fix'], fx, t)
            tw = TwistStamped()
            tw.header.stamp = tm.header.stamp
            tw.twist.linear.x, tw.twist.linear.y = (float('nan') if i == 5 else 4.0), 3.0
            w.write(*TOPICS['vel'], tw, t)
    if layout == 'old':
        bag = write_old_layout(bag, tmp_path / 'old.mcap')
    kind_of = {normalize_topic(t): k for k, (t, _) in TOPICS.items()}
    full = [(kind_of[m.topic], decode(m.msgtype, m.cdr)) for m in read_messages(bag)]
    fast = list(iter_bag_inputs(bag))
    assert [k for k, _ in fast] == [k for k, _ in full] and len(full) == 240
    lazy = 0
    for (kind, rec), (_, msg) in zip(fast, full):
        if kind == 'aba':
            ref = block_from_msg(msg)
            lazy += isinstance(rec, LazyBlock)
            assert (rec.sequence, rec.first_sample_index, rec.sample_rate_hz, rec.stamp_ns, rec.channels,
                    rec.n_samples) == (ref.sequence, ref.first_sample_index, ref.sample_rate_hz, ref.stamp_ns,
                                       ref.channels, ref.n_samples)
            np.testing.assert_array_equal(rec.clipped, ref.clipped)
            np.testing.assert_array_equal(rec.data, ref.data)
            continue
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        ref = to_record(kind, msg)                # the record localizer_input.handle feeds
        if kind == 'tacho':
            assert rec == ref == TachoInput(stamp, float(msg.distance_m), int(msg.direction), float(msg.speed_mps))
        elif kind == 'fix':
            assert (rec.stamp_ns, rec.lat_deg, rec.lon_deg, rec.has_fix) == \
                   (ref.stamp_ns, ref.lat_deg, ref.lon_deg, ref.has_fix) == \
                   (stamp, msg.latitude, msg.longitude, msg.status.status > -1)
            if msg.position_covariance_type == 0:
                assert rec.covariance_enu is None and ref.covariance_enu is None
            else:
                np.testing.assert_array_equal(rec.covariance_enu, msg.position_covariance)
                np.testing.assert_array_equal(ref.covariance_enu, msg.position_covariance)
        elif np.isfinite(msg.twist.linear.x):
            assert rec == ref == VelocityInput(stamp, msg.twist.linear.x, msg.twist.linear.y)
        else:
            assert rec is None and ref is None    # a non-finite velocity is skipped
    # old layout: a full decode where the layout changed (first, new frame id, new channels)
    assert lazy == (60 if layout == 'new' else 60 - 3)
    assert bool(next(r for k, r in fast if k == 'aba' and r.sequence == 7).clipped.any())   # the clipped block
