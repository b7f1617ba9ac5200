"""Localizer core: passage detection both directions and wheels, window alignment and flags."""
import dataclasses

import numpy as np
import pytest

from crossing_detector.localizer import Localizer, LocalizerConfig
from crossing_detector.localizer_sim import T0_NS, SimulatedRun, SimConfig, SimCrossing, feed, feed_one
from crossing_detector.pass_trigger import nose_channels
from crossing_detector.register import Register
from aba_acquisition.channels import Block, ChannelInfo

ROUTE = dict(segments=((700.0, 0.0), (300.0, 1 / 2000)), speed_mps=15.0, accel_mps2=1.5,
             crossings=(SimCrossing(250.0, True, 'left'), SimCrossing(520.0, False, 'right')),
             start_s_m=20.0, end_s_m=760.0, seed=11)


def scenario(**overrides) -> SimulatedRun:
    return SimulatedRun(SimConfig(**{**ROUTE, **overrides}))


def localize(sc: SimulatedRun, extra_crossings=(), **config):
    reg = Register(tuple(sc.crossings) + tuple(extra_crossings))
    loc = Localizer(reg, LocalizerConfig(**config))
    return loc, feed(loc, sc.events())


def origin_error_m(sc: SimulatedRun, p) -> float:
    """True distance of the window origin from the simulated impact of that wheel passage."""
    truth = [t for t in sc.truth if t.crossing_id == p.crossing_id and t.channel_name == p.channel_name
             and t.direction == p.direction]
    assert len(truth) == 1
    i = [c.id for c in sc.crossings].index(p.crossing_id)
    sign = sc.motion_sign((truth[0].stamp_ns - T0_NS) * 1e-9)
    true_past = sign * (truth[0].impact_s_m - sc.config.crossings[i].s_m)
    return sc.wheel_distance_past_nose(p.crossing_id, p.channel_name, p.stamp_ns) - true_past


@pytest.fixture(scope='module')
def out_and_back():
    sc = scenario()
    return sc, *localize(sc)


def test_every_passage_found_with_direction_wheel_and_side(out_and_back):
    sc, loc, passages = out_and_back
    got = sorted((p.crossing_id, p.direction, p.wheel, p.channel_name) for p in passages)
    want = sorted((t.crossing_id, t.direction, t.wheel, t.channel_name) for t in sc.truth)
    assert got == want and len(got) == 8
    # X01 is facing up the route, nose on the left: up the route (coach forward) the leading wheel
    # is axle 1 on the coach's left; back down (coach reversed, trailing) axle 2 leads, and the nose
    # rail is still the coach's left
    x1 = {(p.direction, p.wheel): p.channel_name for p in passages if p.crossing_id == 'X01'}
    assert x1 == {('facing', 'leading'): 'a1_left_z', ('facing', 'rear'): 'a2_left_z',
                  ('trailing', 'leading'): 'a2_left_z', ('trailing', 'rear'): 'a1_left_z'}
    # X02 faces down the route with its nose on the right (seen that way) = the coach's left
    x2 = {(p.direction, p.wheel): p.channel_name for p in passages if p.crossing_id == 'X02'}
    assert x2 == {('trailing', 'leading'): 'a1_left_z', ('trailing', 'rear'): 'a2_left_z',
                  ('facing', 'leading'): 'a2_left_z', ('facing', 'rear'): 'a1_left_z'}


def test_windows_are_aligned_on_the_impact(out_and_back):
    sc, loc, passages = out_and_back
    cfg = loc.config
    for p in passages:
        assert p.complete and p.flags == []
        assert abs(origin_error_m(sc, p)) < 0.05
        expected = cfg.impact_offset_facing_m if p.direction == 'facing' else cfg.impact_offset_trailing_m
        assert p.impact_distance_m == pytest.approx(expected)
        assert p.distance_m[p.impact_index] == pytest.approx(expected, abs=1e-3)
        assert p.distance_m[0] == pytest.approx(-cfg.window_before_m, abs=0.01)
        assert p.distance_m[-1] == pytest.approx(cfg.window_after_m, abs=0.01)
        assert np.all(np.diff(p.distance_m) > 0)
        assert p.speed_mps == pytest.approx(15.0, rel=0.01)
        assert p.aba.size == pytest.approx(3.0 / 15.0 * 25600, rel=0.02)
        assert p.position_sigma_m < cfg.position_sigma_limit_m
        assert abs(p.alignment_shift_m) < cfg.search_sigmas * p.position_sigma_m + cfg.min_search_m
        # the sample at the origin carries the impact stamp; the burst is in the window
        assert p.stamp_ns == T0_NS + round((p.first_sample_index + p.impact_index) * 1e9 / 25600)
        assert np.max(np.abs(p.aba)) > 30.0
        assert p.crossing_type == '54E1-1:9' and p.track == 'sim' and p.run_id == ''
        c = loc.register.by_id(p.crossing_id)
        assert (p.latitude_deg, p.longitude_deg) == (c.lat_deg, c.lon_deg)


def test_status_counts(out_and_back):
    sc, loc, passages = out_and_back
    s = loc.status()
    assert s['initialized'] and s['passages'] == 8 and s['incomplete_passages'] == 0
    assert s['impact_feedback_updates'] == 4 and s['pending'] == 0
    assert s['odometer_scale'] == pytest.approx(1 / 1.005, abs=2e-3)


def test_crossings_off_the_route_are_not_reported():
    sc = scenario(out_and_back=False)
    base = sc.crossings[0]
    lat_off = 30.0 / 111_320.0                       # ~30 m north (the route heads 60 deg)
    extra = (dataclasses.replace(base, id='PARALLEL', lat_deg=base.lat_deg + lat_off),
             dataclasses.replace(base, id='ACROSS', heading_deg=(base.heading_deg + 90.0) % 360.0))
    loc, passages = localize(sc, extra)
    assert {p.crossing_id for p in passages} == {'X01', 'X02'}


def test_missing_blocks_flag_the_window():
    sc = scenario(out_and_back=False)
    t_imp = next(t for t in sc.truth if t.crossing_id == 'X01' and t.wheel == 'leading').stamp_ns
    seq = int((t_imp - T0_NS) * 1e-9 * 25600 // 1280) + 1       # a block right after the impact
    sc = scenario(out_and_back=False, gaps=(seq,))
    loc, passages = localize(sc)
    x1 = [p for p in passages if p.crossing_id == 'X01']
    assert len(x1) == 2                                # flagged, not dropped
    lead = next(p for p in x1 if p.wheel == 'leading')
    assert not lead.complete and 'missing_samples' in lead.flags
    assert np.count_nonzero(lead.aba == 0.0) >= 1280  # missing samples are zeros, not invented
    assert all(p.complete for p in passages if p.crossing_id == 'X02')


def test_clipping_flags_the_window():
    loc, passages = localize(scenario(out_and_back=False, clip_range_mps2=100.0))
    # facing bursts reach 170 m/s^2, trailing ones (half as strong) stay below the range
    assert len(passages) == 4
    for p in passages:
        assert ('clipped' in p.flags) == (p.direction == 'facing')
        assert p.complete == (p.direction == 'trailing')


def test_short_buffer_truncates():
    # 3 m at 15 m/s are 0.2 s: a 0.15 s ring cannot hold the window
    loc, passages = localize(scenario(out_and_back=False), buffer_s=0.15)
    assert len(passages) == 4
    assert all('truncated' in p.flags and not p.complete for p in passages)
    assert all(p.aba.size <= 0.15 * 25600 + 1280 for p in passages)


def test_outage_over_a_crossing_flags_position_uncertain():
    late = dict(out_and_back=False, segments=((1300.0, 0.0),), end_s_m=1250.0,
                crossings=(SimCrossing(450.0, True, 'left'), SimCrossing(1000.0, False, 'right')))
    sc = scenario(**late)
    t_x1 = next(t for t in sc.truth if t.crossing_id == 'X01').stamp_ns
    start = (t_x1 - T0_NS) * 1e-9 + 2.0              # from just after X01 to beyond X02
    sc = scenario(**late, outage=(start, 45.0))
    loc, passages = localize(sc)
    sigma = {p.crossing_id: p.position_sigma_m for p in passages}
    assert sigma['X02'] > 1.3 * sigma['X01']          # 550 m on the odometer alone
    assert all(abs(origin_error_m(sc, p)) < 0.05 for p in passages)   # the signal still aligns them
    limit = 0.5 * (sigma['X01'] + sigma['X02'])
    loc, passages = localize(sc, position_sigma_limit_m=limit)
    for p in passages:
        assert ('position_uncertain' in p.flags) == (p.crossing_id == 'X02')
        assert p.complete == (p.crossing_id == 'X01')


def test_no_impact_in_the_signal_is_flagged():
    loc, passages = localize(scenario(out_and_back=False, burst_mps2=(0.0, 0.0)))
    assert len(passages) == 4
    assert all('impact_not_found' in p.flags and not p.complete for p in passages)
    assert loc.status()['impact_feedback_updates'] == 0


class _EchoRun(SimulatedRun):
    """The simulated run with a band-1 echo 20 ms after every impact: the 280 Hz part of its burst
    at half the amplitude, without the 550 Hz part, so a crest with no major pulse (0.39 of the
    impact's) and less pulse per band-1 amplitude (0.83-0.85 of it) than an impact of its own."""

    def blocks(self):
        cfg, names = self.config, [c.name for c in self.channels]
        for available, block in super().blocks():
            t = block.stamp_ns + np.arange(block.data.shape[1]) * (1e9 / cfg.fs_hz)
            for ti in self.truth:
                dt = (t - ti.stamp_ns) * 1e-9 - 0.02
                amp = 0.5 * cfg.burst_mps2[0] * (1.0 if ti.direction == 'facing' else 0.5)   # as the burst's
                block.data[names.index(ti.channel_name)] += np.where(
                    dt >= 0, amp * np.exp(-np.maximum(dt, 0) / cfg.burst_decay_s[0]) * np.sin(2 * np.pi * 280.0 * dt),
                    0.0).astype(np.float32)
            yield available, block


def test_an_ambiguous_landing_flags_the_passage():
    """A crest 20 ms after the impact that is neither ringing nor an impact of its own: trailing
    it lies toward the nose tip, so the landing is ambiguous and the passage flagged (not complete:
    not assessed), its origin kept on the impact; facing it lies away from the tip: no flag."""
    sc = _EchoRun(SimConfig(**{**ROUTE, 'speed_mps': 10.0, 'noise_mps2': 0.5}))
    loc, passages = localize(sc)
    assert len(passages) == 8
    for p in passages:
        assert abs(origin_error_m(sc, p)) < 0.05
        if p.direction == 'trailing':
            assert 'position_uncertain' in p.flags and not p.complete
        else:
            assert p.flags == [] and p.complete


def test_ring_buffer_memory_is_bounded(out_and_back):
    sc, loc, passages = out_and_back
    held = loc.ring.end_index - loc.ring.start_index
    assert held <= loc.config.buffer_s * 25600 + 1280


def test_nose_channels_rules():
    ch = [ChannelInfo('a1l', axle=1, side='left', offset_from_gps_m=10.0),
          ChannelInfo('a1r', axle=1, side='right', offset_from_gps_m=10.0),
          ChannelInfo('a2l', axle=2, side='left', offset_from_gps_m=7.5),
          ChannelInfo('a2r', axle=2, side='right', offset_from_gps_m=7.5),
          ChannelInfo('a1x', axle=1, side='left', axis='longitudinal', offset_from_gps_m=10.0)]
    names = lambda sel: sorted((c.name, w) for c, w in sel)  # noqa: E731
    assert names(nose_channels(ch, 'left', 'facing', 1)) == [('a1l', 'leading'), ('a2l', 'rear')]
    assert names(nose_channels(ch, 'left', 'trailing', 1)) == [('a1r', 'leading'), ('a2r', 'rear')]
    # coach reversed: channel sides and the leading axle swap
    assert names(nose_channels(ch, 'left', 'facing', -1)) == [('a1r', 'rear'), ('a2r', 'leading')]
    assert names(nose_channels(ch, 'left', 'trailing', -1)) == [('a1l', 'rear'), ('a2l', 'leading')]


def test_config_validation():
    with pytest.raises(ValueError, match='window_after_m'):
        LocalizerConfig(window_after_m=0.0)
    with pytest.raises(ValueError, match='impact_offset_facing_m'):
        LocalizerConfig(impact_offset_facing_m=5.0)
    with pytest.raises(ValueError, match='unknown localizer setting'):
        LocalizerConfig.from_mapping({'window_befor_m': 1.0})
    with pytest.raises(ValueError, match='unknown localizer setting'):
        LocalizerConfig.from_mapping({'fusion.no_such_thing': 1.0})
    cfg = LocalizerConfig.from_mapping({'window_before_m': 0.5, 'fusion.init_baseline_m': 20.0})
    assert cfg.window_before_m == 0.5 and cfg.fusion.init_baseline_m == 20.0
    assert LocalizerConfig.from_mapping(cfg.as_mapping()) == cfg


def test_trigger_fires_once_despite_a_moving_line_and_position_jumps():
    from crossing_detector.geodesy import LocalPlane
    from crossing_detector.pass_trigger import RegisterPlane, PassageTrigger
    from crossing_detector.register import Crossing
    reg = Register((Crossing('N', 't', 52.0, 4.0, 0.0, 'left'),))   # through route heading north
    plane = LocalPlane(52.0, 4.0)
    trig = PassageTrigger(RegisterPlane(reg, plane), 5.0, 30.0, 30.0)
    fired = []
    north = 0.0
    for k in range(200):                               # run north at 0.1 m per step
        north = -10.0 + 0.1 * k
        line = 2.0 if k < 60 else -8.0                 # the line jumps back past us (sigma fell)
        jump = -3.0 if k == 150 else 0.0               # a GPS correction pulls us back once
        fired += trig.step(np.array([0.5, north + jump]), 0.0, line)
    assert [(f.index, f.direction) for f in fired] == [(0, 'facing')]
    # southbound on the same crossing: trailing, after leaving it far behind
    trig2 = PassageTrigger(RegisterPlane(reg, plane), 5.0, 30.0, 30.0)
    fired = [f for k in range(100) for f in trig2.step(np.array([0.0, 10.0 - 0.2 * k]), np.pi, 0.0)]
    assert [(f.index, f.direction) for f in fired] == [(0, 'trailing')]
    # 6 m to the side (a parallel track) or across: nothing
    trig3 = PassageTrigger(RegisterPlane(reg, plane), 5.0, 30.0, 30.0)
    assert not [f for k in range(100) for f in trig3.step(np.array([6.0, -10.0 + 0.2 * k]), 0.0, 0.0)]
    assert not [f for k in range(100) for f in trig3.step(np.array([-10.0 + 0.2 * k, 0.0]), np.pi / 2, 0.0)]
    # a dead-reckoned heading 40 deg off the through route: only fires when its sigma allows it
    off = np.radians(40.0)
    for heading_sigma, expect in ((0.0, []), (np.radians(20.0), [(0, 'facing')])):
        trig4 = PassageTrigger(RegisterPlane(reg, plane), 5.0, 30.0, 30.0)
        fired = [f for k in range(100) for f in trig4.step(np.array([0.0, -10.0 + 0.2 * k]), off, 0.0, 0.0,
                                                            heading_sigma)]
        assert [(f.index, f.direction) for f in fired] == expect


@pytest.mark.parametrize('offset_m', [40.0, 120.0, 400.0])
def test_a_dead_reckoned_position_far_to_the_side_still_fires_within_its_sigma(offset_m):
    """Dead reckoning through a tunnel on a curve: the estimate runs `offset_m` to the side of
    the crossing with a lateral sigma that covers it. The passage must fire (and be flagged by its
    sigma downstream), like the skipped and the stepped trigger: a candidate set limited to the
    along-track reach lost such crossings. With a small sigma it must stay quiet."""
    from crossing_detector.geodesy import LocalPlane
    from crossing_detector.pass_trigger import RegisterPlane, PassageTrigger
    from crossing_detector.register import Crossing
    reg = Register((Crossing('N', 't', 52.0, 4.0, 0.0, 'left'),))   # through route heading north
    plane = LocalPlane(52.0, 4.0)
    for sigma_m, expect in ((offset_m / 2.9, [(0, 'facing')]), (1.0, [])):
        trig = PassageTrigger(RegisterPlane(reg, plane), 5.0, 30.0, 30.0)
        fired = []
        for k in range(400):
            fired += trig.step(np.array([offset_m, -200.0 + 1.0 * k]), 0.0, 0.0, sigma_m)
        assert [(f.index, f.direction) for f in fired] == expect


def test_gps_only_without_tachometer_still_localizes():
    sc = scenario(out_and_back=False)
    loc = Localizer(Register(sc.crossings), LocalizerConfig())
    passages = feed(loc, (ev for ev in sc.events() if ev[0] != 'tacho'))
    assert loc.status()['odometer_source'] == 'gps'
    assert sorted((p.crossing_id, p.wheel) for p in passages) == \
        [('X01', 'leading'), ('X01', 'rear'), ('X02', 'leading'), ('X02', 'rear')]
    for p in passages:
        assert abs(origin_error_m(sc, p)) < 0.05               # the impact still aligns it
        assert p.speed_mps == pytest.approx(15.0, rel=0.03)
        assert ('position_uncertain' in p.flags) == (p.position_sigma_m > loc.config.position_sigma_limit_m)
    # a tight limit flags the GPS-only windows incomplete
    loc = Localizer(Register(sc.crossings), LocalizerConfig(position_sigma_limit_m=0.2))
    passages = feed(loc, (ev for ev in sc.events() if ev[0] != 'tacho'))
    assert len(passages) == 4 and all('position_uncertain' in p.flags and not p.complete for p in passages)


def test_crossings_without_a_nose_channel_or_aba_are_counted():
    # X02 faces down the route with its nose on the left seen that way: the coach's right rail
    sc = scenario(out_and_back=False, crossings=(SimCrossing(250.0, True, 'left'), SimCrossing(520.0, False, 'left')))
    left_only = tuple(c for c in sc.channels if c.side == 'left')

    def only_left(events):
        for ev in events:
            if ev[0] == 'block':
                b = ev[1]
                rows = [i for i, c in enumerate(b.channels) if c.side == 'left']
                ev = ('block', Block(b.sequence, b.first_sample_index, b.sample_rate_hz, b.stamp_ns,
                                     left_only, b.data[rows]))
            yield ev
    loc = Localizer(Register(sc.crossings))
    passages = feed(loc, only_left(sc.events()))
    assert {p.crossing_id for p in passages} == {'X01'}
    assert loc.status()['passed_without_nose_channel'] == 1
    loc = Localizer(Register(sc.crossings))
    assert feed(loc, (ev for ev in sc.events() if ev[0] != 'block')) == []
    assert loc.status()['passed_without_aba'] == 2


def test_shipped_params_yaml_is_the_defaults():
    from pathlib import Path
    from aba_acquisition.params import load_node_params
    yaml_path = Path(__file__).resolve().parents[1] / 'config' / 'localizer.yaml'
    params = load_node_params(str(yaml_path), 'localizer_node')
    assert params.pop('outage_warn_s') == 5.0 and 'register_path' not in params
    assert (params.pop('wait_for_subscribers'), params.pop('wait_timeout_s')) == (0, 30.0)
    assert LocalizerConfig.from_mapping(params) == LocalizerConfig()
    assert set(params) == set(LocalizerConfig().as_mapping())


def _arrival_delay_s(kind: str, lag_s: dict, rng) -> float:
    return lag_s.get(kind, 0.0) + (rng.uniform(0.0, 0.2) if 'jitter' in lag_s else 0.0)


@pytest.mark.parametrize('lag_s', [{'jitter': True}, {'block': 4.0}, {'fix': 4.0, 'vel': 4.0}, {'tacho': 4.0}],
                         ids=['jitter 0.2 s', 'ABA 4 s late', 'GPS 4 s late', 'tacho 4 s late'])
def test_arrival_order_does_not_change_the_passages(lag_s):
    """Arrival jitter, or one topic lagging the others by 4 s (a loaded executor draining a
    backlog in fast replay), gives the passages of the stamp-ordered stream bit for bit."""
    sc = scenario(out_and_back=False)
    events = list(sc.events())
    rng = np.random.default_rng(5)

    def stamp_s(ev):
        b = ev[1] if ev[0] == 'block' else None
        return ((b.stamp_ns if b is not None else ev[1]) - T0_NS) * 1e-9

    # the same messages, arriving late and so interleaved differently; each topic stays in order
    # (DDS delivers a reliable topic in order)
    arrival, last = [], {}
    for i, ev in enumerate(events):
        last[ev[0]] = max(last.get(ev[0], -1.0), i * 1e-9 + stamp_s(ev) + _arrival_delay_s(ev[0], lag_s, rng))
        arrival.append((last[ev[0]], i, ev))
    late = [ev for _, _, ev in sorted(arrival, key=lambda x: x[:2])]
    assert [e[0] for e in late] != [e[0] for e in events]
    a = feed(Localizer(Register(sc.crossings)), events)
    b = feed(Localizer(Register(sc.crossings)), late)
    assert len(a) == len(b) == 4
    for p, q in zip(a, b):
        assert (p.crossing_id, p.channel_name, p.first_sample_index, p.impact_index, p.flags) == \
               (q.crossing_id, q.channel_name, q.first_sample_index, q.impact_index, q.flags)
        np.testing.assert_array_equal(p.distance_m, q.distance_m)
        assert p.speed_mps == q.speed_mps and p.position_sigma_m == q.position_sigma_m


def test_a_silent_stream_is_not_waited_for_beyond_stream_silence_s():
    """The tacho dies: passages still leave the queue, about `stream_silence_s` after the data."""
    sc = scenario(out_and_back=False)
    loc = Localizer(Register(sc.crossings), LocalizerConfig(stream_silence_s=3.0))
    events = list(sc.events())
    stamp = lambda ev: ev[1].stamp_ns if ev[0] == 'block' else ev[1]   # noqa: E731
    cut_ns = stamp(events[len(events) // 3])
    # the tacho stops a third of the way; GPS speed then drives the odometer
    found = []
    for ev in events:
        if ev[0] == 'tacho' and stamp(ev) > cut_ns:
            continue
        got = feed_one(loc, ev)
        found += [(p, stamp(ev)) for p in got]
    assert found, 'nothing left the queue without the tacho'
    assert all(fed_ns - p.stamp_ns < 3.0e9 + 2.5e9 for p, fed_ns in found)


def _feed_with(loc, sc, at_s: float, action) -> list:
    """Feed the scenario; call `action(loc.filter)` once the filter's state passes `at_s`."""
    out, done = [], False
    for ev in sc.events():
        out += feed_one(loc, ev)
        f = loc.filter
        if not done and f.initialized and f.state_ns is not None and f.state_ns >= T0_NS + int(at_s * 1e9):
            action(f)
            done = True
    return out + loc.flush()


@pytest.mark.parametrize('error_deg', [25.0, -60.0])
def test_a_heading_error_is_recovered_and_no_passage_lost(error_deg):
    import math
    from crossing_detector.fusion import PSI
    sc = scenario()
    loc = Localizer(Register(tuple(sc.crossings)), LocalizerConfig())

    def kick(f):
        f.x[PSI] += math.radians(error_deg)
    passages = _feed_with(loc, sc, 10.0, kick)          # 5 s before the first crossing
    assert loc.status()['heading_resets'] >= 1
    assert len(passages) == len(sc.truth) and all(p.complete and p.impact_where_expected for p in passages)
    assert max(abs(origin_error_m(sc, p)) for p in passages) < 0.05


def test_stand_still_does_not_drift_and_the_way_back_is_found():
    sc = scenario(stop_s=120.0)
    loc = Localizer(Register(tuple(sc.crossings)), LocalizerConfig())
    track, out = [], []
    for ev in sc.events():
        out += feed_one(loc, ev)
        f = loc.filter
        if f.initialized and ev[0] == 'fix':
            track.append(((ev[1] - T0_NS) * 1e-9, *f.position_en))
    out += loc.flush()
    t = np.array(track)
    s_true = np.array([float(sc.antenna_s(ti)) for ti in t[:, 0]])
    at_end = np.flatnonzero(np.abs(s_true - s_true.max()) < 1e-6)
    still = t[at_end[0] + 30:at_end[-1] - 30]                 # the dwell, 3 s in from both ends
    assert still[-1, 0] - still[0, 0] > 60.0
    # 3 m GPS noise only averaged (no odometer motion): the position wanders far less than one fix
    assert np.ptp(still[:, 1]) < 1.0 and np.ptp(still[:, 2]) < 1.0
    assert len(out) == len(sc.truth) and all(p.complete for p in out)
    assert {p.direction for p in out} == {'facing', 'trailing'}


def test_integrity_travels_with_the_passage_and_its_assessment(out_and_back):
    from crossing_detector.assess import DetectorConfig
    from crossing_detector.assessment_conv import assessment_to_msg
    from crossing_detector.passage_conv import passage_from_msg, passage_to_msg
    _, _, passages = out_and_back
    assert all(p.impact_where_expected for p in passages if p.complete)
    for p in passages[:2] + [dataclasses.replace(passages[0], impact_where_expected=False, position_sigma_m=3.5)]:
        back = passage_from_msg(passage_to_msg(p))
        assert (back.impact_where_expected, back.position_sigma_m) == (p.impact_where_expected, p.position_sigma_m)
        msg = assessment_to_msg(p, None, 'missing', 3, 'not calibrated', DetectorConfig(), 'test')
        assert (msg.impact_where_expected, msg.position_sigma_m) == (p.impact_where_expected, p.position_sigma_m)
