"""Batch localizer over a real MCAP bag: the same passages as the live core fed the same messages."""
import numpy as np

from aba_acquisition.bag import BagWriter
from crossing_detector.batch import localize_bag
from crossing_detector.localizer import Localizer, LocalizerConfig
from crossing_detector.localizer_input import TOPICS, handle
from crossing_detector.localizer_sim import T0_NS, Scenario, SimConfig, SimCrossing, to_message
from crossing_detector.register import Register

ROUTE = SimConfig(segments=((600.0, 0.0),), speed_mps=15.0, accel_mps2=1.5, out_and_back=False,
                  crossings=(SimCrossing(200.0, True, 'right'), SimCrossing(380.0, False, 'left')),
                  start_s_m=20.0, end_s_m=520.0, seed=31)


def test_bag_replay_gives_the_live_passages(tmp_path):
    sc = Scenario(ROUTE)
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
    sc = Scenario(ROUTE)
    bag = tmp_path / 'no_tacho.mcap'
    with BagWriter(bag, compression='none') as w:
        for ev in sc.events():
            kind, msg = to_message(ev)
            if kind in ('tacho', 'aba'):
                continue
            topic, msgtype = TOPICS[kind]
            w.write(topic, msgtype, msg, log_time_ns=int(ev[1]))
    assert localize_bag(bag, Register(sc.crossings)) == []
