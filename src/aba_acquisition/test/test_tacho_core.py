"""Tacho core: Odometer, QuadratureDecoder, SpeedProfile and pulse times (thesis 5.2.1)."""
import math

import numpy as np
import pytest

from aba_acquisition.tacho import (DIRECTION_FORWARD, DIRECTION_REVERSE, DIRECTION_UNKNOWN, Odometer,
                                   QuadratureDecoder, SpeedProfile, distance_per_pulse_m, pulse_times_s)

PPR, D = 100, 0.92
DPP = math.pi * D / PPR


def pulses_at_speed(speed_mps, duration_s, t0_s=0.0):
    n = int(duration_s * speed_mps / DPP)
    return [int((t0_s + (k + 1) * DPP / speed_mps) * 1e9) for k in range(n)]


def test_distance_per_pulse():
    assert distance_per_pulse_m(D, PPR) == pytest.approx(DPP)
    with pytest.raises(ValueError):
        distance_per_pulse_m(0.0, PPR)
    with pytest.raises(ValueError):
        distance_per_pulse_m(D, 0)


def test_constant_speed_distance_and_pulses():
    odo = Odometer(PPR, D)
    times = pulses_at_speed(20.0, 2.0)
    odo.add_pulses(times, DIRECTION_FORWARD)
    r = odo.reading(times[-1])
    assert r.pulses == len(times)
    assert r.distance_m == pytest.approx(len(times) * DPP)
    assert r.speed_mps == pytest.approx(20.0, rel=1e-6)
    assert r.direction == DIRECTION_FORWARD and r.stamp_ns == times[-1]


def test_low_speed_bound_and_standstill_timeout():
    odo = Odometer(PPR, D, standstill_timeout_s=2.0)
    times = pulses_at_speed(10.0, 1.0)
    odo.add_pulses(times)
    last = times[-1]
    assert odo.speed_mps(last) == pytest.approx(10.0, rel=1e-6)
    # no pulse for 0.5 s: at most one pulse distance in 0.5 s
    assert odo.speed_mps(last + int(0.5e9)) == pytest.approx(DPP / 0.5)
    assert odo.speed_mps(last + int(2.1e9)) == 0.0
    assert odo.reading(last + int(3e9)).distance_m == pytest.approx(len(times) * DPP)


def test_single_pulse_gives_no_speed():
    odo = Odometer(PPR, D)
    odo.add_pulse(1_000_000_000)
    assert odo.speed_mps(1_000_000_000) == 0.0 and odo.pulses == 1


def test_reverse_distance_is_negative_and_pulses_count_both_ways():
    odo = Odometer(PPR, D)
    fwd = pulses_at_speed(5.0, 1.0)
    odo.add_pulses(fwd, DIRECTION_FORWARD)
    back = pulses_at_speed(5.0, 0.5, t0_s=fwd[-1] / 1e9)
    odo.add_pulses(back, DIRECTION_REVERSE)
    r = odo.reading(back[-1])
    assert r.pulses == len(fwd) + len(back)
    assert r.distance_m == pytest.approx((len(fwd) - len(back)) * DPP)
    assert r.direction == DIRECTION_REVERSE
    assert r.speed_mps == pytest.approx(5.0, rel=1e-6)    # only pulses after the reversal


def test_out_of_order_pulse_counted_and_ignored():
    odo = Odometer(PPR, D)
    odo.add_pulses([100, 200, 150])
    assert odo.pulses == 2 and odo.out_of_order == 1


def test_memory_bounded_at_high_pulse_rate():
    odo = Odometer(10000, D, speed_window_s=1.0, max_window_pulses=512)
    odo.add_pulses(range(0, 10_000_000_000, 100_000))   # 10 kHz for 10 s
    assert len(odo._times) <= 512
    assert odo.speed_mps(10_000_000_000 - 100_000) == pytest.approx(math.pi * D / 10000 / 1e-4, rel=1e-6)


def test_quadrature_decoder():
    q = QuadratureDecoder()
    # forward: A rises while B is low, then B rises, A falls, B falls
    assert q.edge('A', True) == DIRECTION_FORWARD
    assert q.edge('B', True) is None
    assert q.edge('A', False) is None
    assert q.edge('B', False) is None
    # reverse: B rises first, then A rises while B is high
    q.edge('B', True)
    assert q.edge('A', True) == DIRECTION_REVERSE
    with pytest.raises(ValueError):
        q.edge('Z', True)


def test_speed_profile_distance_is_the_integral():
    p = SpeedProfile([0.0, 10.0, 20.0, 30.0], [0.0, 20.0, 20.0, 0.0])
    assert p.distance([0.0, 10.0, 20.0, 30.0, 40.0]).tolist() == pytest.approx([0, 100, 300, 400, 400])
    t = np.linspace(0, 30, 30001)
    numeric = np.concatenate([[0], np.cumsum((p.speed(t)[1:] + p.speed(t)[:-1]) / 2 * np.diff(t))])
    np.testing.assert_allclose(p.distance(t), numeric, atol=1e-6)
    looped = SpeedProfile([0.0, 10.0], [10.0, 10.0], loop=True)
    assert float(looped.distance(25.0)) == pytest.approx(250.0)
    assert float(looped.speed(15.0)) == pytest.approx(10.0)


@pytest.mark.parametrize('times,speeds', [([1.0], [1.0]), ([0.0, 0.0], [1, 1]), ([0.0], [-1.0]),
                                          ([0.0, 1.0], [1.0])])
def test_bad_profiles_raise(times, speeds):
    with pytest.raises(ValueError):
        SpeedProfile(times, speeds)


def test_pulse_times_follow_distance_and_chunks_do_not_repeat():
    p = SpeedProfile([0.0, 5.0, 10.0], [0.0, 10.0, 10.0])
    whole = p.pulse_times_s(0.0, 10.0, DPP, 0)
    assert len(whole) == int(float(p.distance(10.0)) / DPP)
    np.testing.assert_allclose(p.distance(whole), (np.arange(len(whole)) + 1) * DPP, atol=1e-4)
    chunks, n, t = [], 0, 0.0
    for t1 in np.arange(0.02, 10.0 + 1e-9, 0.02):
        ts = p.pulse_times_s(t, t1, DPP, n)
        chunks.extend(ts)
        n += len(ts)
        t = t1
    np.testing.assert_allclose(chunks, whole, atol=1e-6)


def test_pulse_times_s_rejects_decreasing_distance():
    with pytest.raises(ValueError):
        pulse_times_s(np.array([0.0, 1.0]), np.array([1.0, 0.0]), DPP)


def test_odometer_reproduces_a_profile():
    p = SpeedProfile([0.0, 4.0, 8.0], [0.0, 20.0, 20.0])
    odo = Odometer(PPR, D, speed_window_s=0.1)
    odo.add_pulses((p.pulse_times_s(0.0, 8.0, DPP, 0) * 1e9).astype(np.int64), DIRECTION_UNKNOWN)
    r = odo.reading(int(8e9))
    assert r.distance_m == pytest.approx(float(p.distance(8.0)), abs=DPP)
    assert r.speed_mps == pytest.approx(20.0, rel=1e-3)
