"""The landing among the SAWP[band1] crests of a search range (issue 16, `impact_search`):
a weld run over faster than the nose, a nose-slope irregularity beyond the landing, the ringing
after an impact, and a rival crest that is not clearly out-ranked."""
import numpy as np
import pytest
from scipy.ndimage import uniform_filter1d

from crossing_detector.assess import assess_window, find_impact, locate_impact, sawp_curves
from crossing_detector.impact_search import (MIN_SPEED_MPS, SPEED_SPAN_S, ImpactPrior, ImpactPulse, LandingAxis,
                                             choose_crest, landing_crest, speed_mps)

FS_HZ = 25600.0


def burst(n: int, at: int, amplitude: float, tau_s: float = 0.004, f_hz: float = 290.0,
          pulse_share: float = 1.0) -> np.ndarray:
    """A 1 ms force pulse at sample `at` (`pulse_share` of it; 0: band-1 ringing alone) and the
    band-1 ringing it excites."""
    t = (np.arange(n) - at) / FS_HZ
    pulse = np.where(np.abs(t) <= 0.0005, np.cos(np.pi * t / 0.001), 0.0)
    ring = np.where(t >= 0, np.exp(-np.clip(t, 0, None) / tau_s) * np.sin(2 * np.pi * f_hz * t), 0.0)
    return amplitude * (pulse_share * pulse + 0.6 * ring)


def braking_run(v0_mps: float, v1_mps: float, length_m: float, nose_at_m: float):
    """Distance from the nose tip of every sample of a run braking evenly from v0 to v1."""
    a = (v1_mps ** 2 - v0_mps ** 2) / (2 * length_m)
    t_end = (v1_mps - v0_mps) / a
    t = np.arange(int(t_end * FS_HZ)) / FS_HZ
    return v0_mps * t + 0.5 * a * t * t - nose_at_m


def sample_at(x: np.ndarray, at_m: float) -> int:
    return int(np.searchsorted(x, at_m))


def noise(n: int, seed: int, level: float = 0.5) -> np.ndarray:
    return np.random.default_rng(seed).normal(0.0, level, n)



@pytest.mark.parametrize('fs_hz', [FS_HZ, 8000.0, 50.0])
def test_speed_at_some_samples_is_the_running_mean_of_the_gradient(fs_hz):
    """The speed at chosen samples (the crests), at the ends too, is the centred running mean of
    |gradient| over SPEED_SPAN_S with the ends continued flat, as over the whole window."""
    x = braking_run(2.5, 0.2, 3.0, nose_at_m=1.0)[::int(FS_HZ // fs_hz)]
    size = max(1, int(round(SPEED_SPAN_S * fs_hz)) | 1)
    ref = np.maximum(uniform_filter1d(np.abs(np.gradient(x)) * fs_hz, size, mode='nearest'), MIN_SPEED_MPS)
    at = np.array([0, 1, 7, x.size // 3, x.size // 2, x.size - 2, x.size - 1])
    # both running sums round differently: within 1e-10 over 57,000 samples
    np.testing.assert_allclose(speed_mps(x, fs_hz, at), ref[at], rtol=1e-10)
    np.testing.assert_allclose(speed_mps(x, fs_hz), ref, rtol=1e-10)
    assert ref.min() == MIN_SPEED_MPS < ref.max()                  # the floor and real speeds both seen
    assert speed_mps(x, fs_hz, np.array([], dtype=np.int64)).size == 0
    np.testing.assert_array_equal(speed_mps(x[:1], fs_hz), [MIN_SPEED_MPS])

@pytest.mark.parametrize('seed', [1, 2, 3])
def test_a_weld_run_over_faster_does_not_outrank_the_low_speed_nose_impact(seed):
    """Braking from 2.5 to 0.9 m/s: a weld 3.75 m before the nose, less rough than the nose, out-ranks
    it 3.4 times in raw SAWP (its ABA grows with speed); normalised for speed, the nose's landing is
    found, and with the prior (sigma 1.26 m, just initialised) the weld is no rival."""
    x = braking_run(2.5, 0.9, 4.5, nose_at_m=4.2)
    weld, nose = sample_at(x, -3.5), sample_at(x, 0.25)
    v = speed_mps(x, FS_HZ)
    aba = burst(x.size, weld, 40.0 * v[weld]) + burst(x.size, nose, 60.0 * v[nose]) + noise(x.size, seed)
    b1 = sawp_curves(aba, FS_HZ)[0]
    assert abs(find_impact(aba, FS_HZ, band1=b1) - weld) < 0.002 * FS_HZ      # the crest alone: the weld
    prior = ImpactPrior(x, 0.25, 1.26, 25.0 * float(np.median(b1)))
    j, rival = locate_impact(aba, FS_HZ, band1=b1, prior=prior)
    assert abs(x[j] - x[nose]) < 0.005 and not rival


def test_a_rival_crest_not_clearly_outranked_is_reported():
    """Two impacts at the same speed, at the expected position and a slightly weaker one 0.8 m
    after it, with a sigma of 2 m: the first is not clearly more likely, the caller is told."""
    x = np.arange(int(3.0 / 5.0 * FS_HZ)) / FS_HZ * 5.0 - 1.5
    a, b = sample_at(x, 0.25), sample_at(x, 1.05)
    aba = burst(x.size, a, 200.0) + burst(x.size, b, 160.0) + noise(x.size, 4)
    b1 = sawp_curves(aba, FS_HZ)[0]
    j, rival = locate_impact(aba, FS_HZ, band1=b1, prior=ImpactPrior(x, 0.25, 2.0))
    assert abs(j - a) < 0.001 * FS_HZ and rival
    # the same with an honest sigma of 0.2 m: out-ranked by far, no rival
    assert not locate_impact(aba, FS_HZ, band1=b1, prior=ImpactPrior(x, 0.25, 0.2))[1]


@pytest.mark.parametrize('expected_m', [0.25, -0.25])
def test_the_landing_is_the_distinct_crest_nearest_the_nose_tip(expected_m):
    """A larger irregularity 0.12 m beyond the landing (facing: after it; trailing: before it, the
    wheel comes from the nose): the landing is taken; its ringing is not a landing."""
    sign = 1.0 if expected_m > 0 else -1.0
    v = 4.0
    x = np.arange(int(1.6 / v * FS_HZ)) / FS_HZ * v - 0.8       # + in the running direction
    land, irreg = sample_at(x, expected_m), sample_at(x, expected_m + sign * 0.12)
    aba = burst(x.size, land, 60.0) + burst(x.size, irreg, 180.0)
    aba = aba + noise(x.size, 5, 0.2)
    b1 = sawp_curves(aba, FS_HZ)[0]
    assert abs(int(np.argmax(b1)) - irreg) < 0.01 * FS_HZ             # the irregularity out-ranks it
    j, rival = locate_impact(aba, FS_HZ, band1=b1, prior=ImpactPrior(x, expected_m, 0.15))
    assert abs(j - land) <= 0.0005 * FS_HZ and not rival
    # a single impact with long ringing (shallow valleys): its own crest, whichever the direction
    ring = burst(x.size, land, 100.0, tau_s=0.03) + noise(x.size, 6, 0.2)
    b1r = sawp_curves(ring, FS_HZ)[0]
    c = choose_crest(b1r, 0, x.size, FS_HZ, ImpactPrior(x, expected_m, 0.15)).crest
    assert c == int(np.argmax(b1r))


AFTER_RESPONSE_MPS = 16.0


def after_response_window(pulse_share: float) -> tuple[np.ndarray, np.ndarray, int, int]:
    """(ABA, distance from the nose tip, landing, late crest's impact): trailing at 16 m/s, a
    band-1 crest 13 ms after the landing with `pulse_share` of a pulse of its own."""
    v = AFTER_RESPONSE_MPS
    x = np.arange(int(1.6 / v * FS_HZ)) / FS_HZ * v - 0.8
    land = sample_at(x, -0.25)
    late = land + int(0.013 * FS_HZ)
    aba = burst(x.size, land, 180.0) + burst(x.size, late, 100.0, pulse_share=pulse_share) + noise(x.size, 5, 0.2)
    return aba, x, land, late


@pytest.mark.parametrize('pulse_share, taken, flagged', [(0.0, False, False), (0.75, False, True), (1.0, True, False)])
def test_a_crest_toward_the_tip_is_the_landing_only_with_an_impact_of_its_own(pulse_share, taken, flagged):
    """Trailing at 16 m/s, a band-1 crest 13 ms after the impact, at 0.19-0.27 of its SAWP with a
    valley below DISTINCT_VALLEY before it (as the FE model's after-response): band-1 ringing with
    no pulse of its own is not the landing (no flag); an impact as impulsive as the first is; in
    between the landing is ambiguous: the first crest is kept (the larger SAWP) and flagged, and
    `assess_window` carries the flag (not when the caller gives the impact)."""
    aba, x, land, late = after_response_window(pulse_share)
    b1 = sawp_curves(aba, FS_HZ)[0]
    axis = LandingAxis(x, False)
    # the premise: a distinct crest nearer the tip, which SAWP alone takes for the landing
    assert 0 <= landing_crest(b1, 0, x.size, FS_HZ, axis).crest - late < 0.004 * FS_HZ
    want = late if taken else land
    for found, rival in (locate_impact(aba, FS_HZ, band1=b1, prior=ImpactPrior(x, -0.25, 0.15)),
                         locate_impact(aba, FS_HZ, band1=b1, axis=axis)):
        assert abs(found - want) <= 0.0005 * FS_HZ and rival == flagged
    a = assess_window(aba, FS_HZ, 1.0, axis=axis)
    assert abs(a.impact_index - want) <= 0.0005 * FS_HZ and a.landing_ambiguous == flagged
    assert a.to_dict()['landing_ambiguous'] == flagged
    assert not assess_window(aba, FS_HZ, 1.0, impact_index=a.impact_index).landing_ambiguous


def test_prior_and_distances_are_checked():
    with pytest.raises(ValueError, match='sigma'):
        ImpactPrior(np.zeros(4), 0.25, 0.0)
    with pytest.raises(ValueError, match='distances'):
        choose_crest(np.ones(10, dtype=np.float32), 0, 10, FS_HZ, ImpactPrior(np.zeros(4), 0.25, 0.1))
    with pytest.raises(ValueError, match='distances'):
        landing_crest(np.ones(10, dtype=np.float32), 0, 10, FS_HZ, LandingAxis(np.zeros(4), True))
    with pytest.raises(ValueError, match='impact pulse'):
        landing_crest(np.ones(10, dtype=np.float32), 0, 10, FS_HZ, LandingAxis(np.zeros(10), True),
                      ImpactPulse(np.zeros(4), 3))
    with pytest.raises(ValueError, match='speed'):
        LandingAxis.constant_speed(10, FS_HZ, 0.0, True)
    with pytest.raises(ValueError, match='not both'):
        locate_impact(np.ones(10), FS_HZ, band1=np.ones(10), prior=ImpactPrior(np.zeros(10), 0.25, 0.1),
                      axis=LandingAxis(np.zeros(10), True))


def test_a_weld_the_signal_prefers_but_the_prior_rules_out_is_flagged():
    """The weld rougher than the nose even after the speed normalisation: the signal takes the
    weld, the prior (the nose expected where it is, sigma 1.26 m) contradicts it: a rival."""
    x = braking_run(2.5, 0.9, 4.5, nose_at_m=4.2)
    weld, nose = sample_at(x, -3.5), sample_at(x, 0.25)
    v = speed_mps(x, FS_HZ)
    aba = burst(x.size, weld, 60.0 * v[weld]) + burst(x.size, nose, 50.0 * v[nose]) + noise(x.size, 7)
    b1 = sawp_curves(aba, FS_HZ)[0]
    assert locate_impact(aba, FS_HZ, band1=b1, prior=ImpactPrior(x, 0.25, 1.26))[1]


def _crests_numpy(b1, lo, hi, fs_hz, x, facing, min_crest, pulse=None):
    """The crest rules written with NumPy and SciPy (find_peaks, np.median, the gradient's
    running mean by uniform_filter1d, a stable sort toward the tip, the pulse test on a list):
    the oracle of the compiled ones."""
    from crossing_detector.impact_search import (CLUSTER_M, DISTINCT_VALLEY, IMPACT_PEAK_FRACTION, IMPULSIVE,
                                                 LANDING_FRACTION, NOISE_CRESTS, RINGING)
    from scipy.signal import find_peaks
    peaks = find_peaks(b1[lo:hi])[0] + lo
    if peaks.size == 0:
        return None
    height = b1[peaks].astype(np.float64)
    impact = height >= max(min_crest, NOISE_CRESTS * float(np.median(height)))
    if x is None:
        k = int(np.argmax(height))
        return peaks, height, impact, k, k, False
    size = max(1, int(round(SPEED_SPAN_S * fs_hz)) | 1)
    speed = np.maximum(uniform_filter1d(np.abs(np.gradient(x)) * fs_hz, size, mode='nearest'), MIN_SPEED_MPS)[peaks]
    score = height / speed ** 2
    k = int(np.argmax(score))
    ahead = (x[peaks] - x[peaks[k]]) * (-1.0 if facing else 1.0)
    near = np.flatnonzero((ahead > 0) & (ahead <= CLUSTER_M) & (score >= LANDING_FRACTION * score[k]) & impact)

    def distinct(i, j):
        a, b = min(i, j), max(i, j)
        return b1[a:b + 1].min() <= DISTINCT_VALLEY * min(float(b1[i]), float(b1[j]))

    def pulse_at(p):
        return float(pulse.envelope[max(0, p - pulse.lag):p + 1].max())
    top = 0.0 if pulse is None else pulse_at(peaks[k])
    major = {int(i): pulse_at(peaks[i]) / top if top > 0 else np.inf for i in near}
    impulse = {i: (r / np.sqrt(b1[peaks[i]] / b1[peaks[k]]) if min(b1[peaks[i]], b1[peaks[k]]) > 0 else 0.0)
               if top > 0 else np.inf
               for i, r in major.items()}
    candidates = [int(i) for i in near[np.argsort(-ahead[near], kind='stable')] if distinct(peaks[i], peaks[k])]
    own = [i for i in candidates if major[i] >= IMPACT_PEAK_FRACTION or impulse[i] >= IMPULSIVE]
    landing = own[0] if own else k
    unsure = [ahead[i] for i in candidates if i not in own and impulse[i] >= RINGING]
    ambiguous = bool(unsure) and max(unsure) > (ahead[landing] if landing != k else 0.0)
    return peaks, score, impact, k, landing, ambiguous


def _rival_numpy(b1, x, prior, peaks, score, impact, best, landing, ambiguous):
    """`choose_crest`'s rival test in NumPy: an ambiguous landing, or a distinct impact crest beyond
    CLUSTER_M of the best whose prior-weighted score reaches RIVAL_RATIO of the chosen crossing's."""
    from crossing_detector.impact_search import CLUSTER_M, DISTINCT_VALLEY, RIVAL_RATIO
    z = (x[peaks] - prior.expected_m) / prior.sigma_m
    odds = score * np.exp(-0.5 * z * z)
    own = np.abs(x[peaks] - x[peaks[best]]) <= CLUSTER_M
    chosen = max(odds[best], odds[landing])
    top = peaks[best]
    return ambiguous or any(b1[min(p, top):max(p, top) + 1].min() <= DISTINCT_VALLEY * min(float(b1[p]), float(b1[top]))
                            for p in peaks[(odds >= RIVAL_RATIO * chosen) & impact & ~own])


def test_the_compiled_crest_rules_choose_as_the_numpy_rules():
    """`_crests` (compiled) against the same rules in NumPy/SciPy on generated SAWP curves: bursts
    at random places over noise, quantised so that plateaus and equal crests occur, on distance
    axes that brake, stand still, reverse or have no axis; crests, median test, choice of the best
    and of the landing equal (the speed-normalised scores to 1e-9: the running means' sums round
    in a different order), and with a prior on the axis the rival test; every other window with
    its impact pulse (`assess.impact_pulse`), which turns landings down and makes them ambiguous."""
    from crossing_detector.assess import impact_pulse
    from crossing_detector.impact_search import _crests
    rng = np.random.default_rng(12)
    rivals, moved, ambiguous = 0, 0, 0
    for trial in range(180):
        n = int(rng.integers(300, 6000))
        v = np.clip(rng.normal(3.0, 2.0) * rng.choice([1.0, 5.0]) + np.cumsum(rng.normal(0, 0.02, n)), -2.0, None)
        v[rng.integers(0, n):][:int(rng.integers(0, n // 3 + 1))] = 0.0    # a stand-still
        x = np.cumsum(v) / FS_HZ - float(rng.uniform(0, 1))
        aba = noise(n, int(rng.integers(1 << 30)), float(rng.uniform(0.05, 1.0)))
        at = list(rng.integers(0, n, int(rng.integers(0, 6))))
        far = np.flatnonzero(np.abs(x - x[0]) > 0.4)
        if far.size:                                            # two impacts 0.4 m or more apart
            at += [0 + int(rng.integers(0, 50)), int(rng.choice(far))]
        for i in at:
            aba += burst(n, int(i), float(rng.uniform(5, 200)), tau_s=float(rng.uniform(0.001, 0.01)))
        b1 = np.abs(aba).astype(np.float32) if rng.random() < 0.5 else sawp_curves(aba, FS_HZ)[0]
        if rng.random() < 0.5:                                  # plateaus and equal crests
            b1 = (np.round(b1 * 4 / b1.max()) * b1.max() / 4).astype(np.float32)
        lo = int(rng.integers(0, n // 2))
        hi = int(rng.integers(lo + 1, n + 1))
        facing, min_crest = bool(rng.random() < 0.5), float(rng.choice([0.0, np.median(b1) * 4]))
        pulse = impact_pulse(aba, FS_HZ) if trial % 2 else None
        for axis_x in (x, None):
            axis = None if axis_x is None else LandingAxis(axis_x, facing)
            got = _crests(b1, lo, hi, FS_HZ, axis, min_crest, pulse)
            want = _crests_numpy(b1, lo, hi, FS_HZ, axis_x, facing, min_crest, pulse)
            if want is None:
                assert got is None
                continue
            np.testing.assert_array_equal(got.peaks, want[0])
            np.testing.assert_allclose(got.score, want[1], rtol=1e-9)
            np.testing.assert_array_equal(got.impact, want[2])
            assert (got.best, got.landing, got.ambiguous) == want[3:]
            if axis is None:
                continue
            ambiguous += want[5]
            moved += want[4] != _crests_numpy(b1, lo, hi, FS_HZ, axis_x, facing, min_crest)[4]
            impacts = want[0][want[2]]
            on = np.concatenate((rng.choice(impacts, min(3, impacts.size), replace=False), rng.choice(want[0], 2)))
            for at in on:                                           # priors on impact crests and on any
                expected = float(x[at])
                prior = ImpactPrior(x, expected, float(rng.uniform(0.05, 3.0)), min_crest)
                want = _crests_numpy(b1, lo, hi, FS_HZ, x, expected >= 0, min_crest, pulse)   # the prior's direction
                rival = _rival_numpy(b1, x, prior, *want)
                choice = choose_crest(b1, lo, hi, FS_HZ, prior, pulse)
                assert (choice.crest, choice.rival) == (int(want[0][want[4]]), rival)
                rivals += rival
    assert rivals >= 10                             # rivals found and not found
    assert moved >= 2 and ambiguous >= 1            # the pulse test took effect both ways


def test_the_compiled_running_mean_is_scipys_bit_for_bit():
    """`assess._running_mean` (the impact onset's zero-phase boxcar, compiled) equals SciPy's
    `uniform_filter1d(mode='nearest')` exactly: windows shorter and longer than the signal, data
    spanning 10 orders of magnitude (the running sum's rounding is SciPy's)."""
    from crossing_detector.assess import _running_mean
    rng = np.random.default_rng(8)
    for _ in range(300):
        n, size = int(rng.integers(1, 2000)), int(rng.integers(0, 300)) | 1
        x = rng.normal(0.0, 10.0 ** rng.uniform(-5, 5), n) * np.where(rng.random(n) < 0.01, 1e6, 1.0)
        np.testing.assert_array_equal(_running_mean(x, size), uniform_filter1d(x, size, mode='nearest'))


def _onset_numpy(aba, fs_hz, crest):
    """`impact_onset` written with SciPy's uniform_filter1d: the oracle of the compiled one."""
    from crossing_detector.assess import IMPACT_BAND_HZ, IMPACT_PEAK_FRACTION, _odd, crest_lag_bound_samples
    lag = crest_lag_bound_samples(fs_hz)
    n_hp, n_lp = _odd(fs_hz / IMPACT_BAND_HZ[0]), _odd(fs_hz / IMPACT_BAND_HZ[1])
    lo, hi = max(0, crest - lag), min(aba.size, crest + 1)
    margin = n_hp // 2 + n_lp // 2 + 1
    a, b = max(0, lo - margin), min(aba.size, hi + margin)
    if hi - lo < 3:
        return crest
    seg = aba[a:b].astype(np.float64)
    y = np.abs(uniform_filter1d(seg - uniform_filter1d(seg, n_hp, mode='nearest'), n_lp, mode='nearest'))[lo - a:hi - a]
    if not y.max() > 0:
        return crest
    inner = y[1:-1]
    major = np.flatnonzero((inner >= IMPACT_PEAK_FRACTION * y.max()) & (inner > y[:-2]) & (inner >= y[2:]))
    return lo + (int(major[0]) + 1 if major.size else int(np.argmax(y)))


@pytest.mark.parametrize('fs_hz', [FS_HZ, 8000.0])
def test_the_compiled_impact_onset_is_the_scipy_one(fs_hz):
    """`impact_onset` (compiled) against the same steps with SciPy on generated windows: bursts
    of several sizes over noise, crests anywhere (the window's ends included), flat zero windows."""
    from crossing_detector.assess import impact_onset
    rng = np.random.default_rng(int(fs_hz))
    moved = 0
    for _ in range(120):
        n = int(rng.integers(50, 4000))
        aba = noise(n, int(rng.integers(1 << 30)), float(rng.uniform(0.01, 1.0))).astype(np.float32)
        for at in rng.integers(0, n, int(rng.integers(0, 4))):
            aba += burst(n, int(at), float(rng.uniform(1, 100))).astype(np.float32)
        if rng.random() < 0.05:
            aba[:] = 0.0
        for crest in (0, 1, n - 1, *rng.integers(0, n, 6)):
            want = _onset_numpy(aba, fs_hz, int(crest))
            assert impact_onset(aba, fs_hz, int(crest)) == want
            moved += want != crest
    assert moved > 100                              # the onsets are before their crests, not the crests


def _crest_curve(x, crests, bridge=None):
    """A SAWP-like curve on the distances x: narrow crests (position [m], height) over 0.5, small
    ripples beyond 1.4 m (they set the median crest height, so the crests are impacts), and
    optionally a shelf at `bridge[2]` between the positions bridge[0] and bridge[1] (no valley)."""
    y = 0.5 + 0.25 * (x > 1.4) * (1.0 + np.sin(2 * np.pi * x / 0.05))
    for at, h in crests:
        y = np.maximum(y, h * np.exp(-0.5 * ((x - at) / 0.01) ** 2))
    if bridge is not None:
        y = np.where((x > bridge[0]) & (x < bridge[1]), np.maximum(y, bridge[2]), y)
    return y.astype(np.float32)


def test_a_rival_must_be_distinct_and_is_judged_against_the_landings_odds():
    """Two rules of the rival test, on constructed curves (constant speed): a crest 0.7 m away as
    likely as the chosen one is a rival only if SAWP falls between them (no rival across a shelf
    at 8 of 9); and a crest is measured against the better of the best crest's and the landing's
    odds (here the landing's, 6 against 4.1, so odds of 2.55 are no rival)."""
    x = np.linspace(0.0, 2.0, 4000)
    n = x.size
    shelf = _crest_curve(x, [(0.5, 10.0), (1.2, 9.0)], bridge=(0.5, 1.2, 8.0))
    valley = _crest_curve(x, [(0.5, 10.0), (1.2, 9.0)])
    prior = ImpactPrior(x, 0.5, 3.0)
    for b1, rival in ((shelf, False), (valley, True)):
        choice = choose_crest(b1, 0, n, FS_HZ, prior)
        assert abs(x[choice.crest] - 0.5) < 0.001 and choice.rival == rival
    # best at 0.6 m, the landing 0.2 m toward the tip (facing: before it), a crest at 0.25 m
    b1 = _crest_curve(x, [(0.6, 10.0), (0.4, 6.0), (0.25, 4.2)])
    choice = choose_crest(b1, 0, n, FS_HZ, ImpactPrior(x, 0.4, 0.15))
    assert abs(x[choice.crest] - 0.4) < 0.001 and not choice.rival
