"""Which SAWP[band1] crest of a window is the wheel's landing (issue 16). ROS-free; every impact
search uses it (`assess.locate_impact`): the localizer with the expected impact (`ImpactPrior`),
`crossing-diagnose` and `assess_window` with the window's own distance axis (`LandingAxis`).

Three things besides the crossing's landing make band-1 crests in a search range:

- a weld or joint, metres away (thesis 5.2.1 Fig. 5.5: "amplitude and duration differ only little
  from a crossing's"), possibly run over faster than the nose when the coach brakes or starts;
- a nose-slope irregularity of the same crossing (type 2, D_N2 "beyond ~0.33 m", thesis 5.2.2;
  repaired, 5.4.3), i.e. farther from the nose tip than the landing (0.23-0.35 m): after it
  facing, before it trailing. At a few m/s its wavelength puts it into band 1 and it out-ranks the
  landing (docs/fe-model.md), while the SAWP algorithm needs the landing as its origin (arrow A
  before arrow B, thesis 5.3.1);
- the ringing after an impact: a crest on its decay, with no deep valley before it, or with one
  (the FE model's trailing after-response, a band-1 crest 12-15 ms past the landing: valleys down
  to 0.40 of it, docs/localizer.md "Probe routes"), but without an impact of its own.

So every crest is scored by its SAWP normalised for the speed it was run over at (the dynamic
contact force of a dip of given angle, and the ABA it excites, grow about linearly with speed,
thesis 2.4 / docs/fe-model.md; SAWP is a power: V^2); the best crest's crossing is then searched
toward the nose tip for a distinct crest (a valley below `DISTINCT_VALLEY` of it) within
`CLUSTER_M` that is an impact, not noise, and, where the caller gives the window's broadband ABA
(`ImpactPulse`), an impact of its own: its broadband pulse a major one against the best crest's
(`IMPACT_PEAK_FRACTION`), or its pulse per band-1 amplitude as the best's (`IMPULSIVE`); the
landing is the one nearest the tip. A crest that is neither, but whose pulse per amplitude is above
ringing's (`RINGING`), is not taken and makes the landing ambiguous: the caller flags the passage,
as for a rival (the crest nearer the best is kept: its SAWP is the larger, so an error errs toward
an alarm, not toward a false "healthy"). The choice rests
on the signal alone (a position sigma can be optimistic: 2.5 sigma off after an initialisation in
the benchmark routes); the prior position only judges it: a distinct impact crest elsewhere whose
score times its prior weight reaches `RIVAL_RATIO` of the chosen crossing's best is a rival, and
the caller flags the passage rather than pick one silently.

Without a distance axis (a bare ABA window of unknown speed and direction) the data allow the first
step only: the speed is taken as constant over the window, so the score is the SAWP itself, and the
landing is the largest crest (thesis 5.2.1); an irregularity out-ranking the landing at a few m/s
is then taken for it.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numba import njit, types

#: SAWP grows like V^2 (a dip's impact velocity and force grow like V; SAWP is their square);
#: the thesis's trailing band-1 growth (+127-165 % for 28 -> 36 km/h, 4.3.2) is steeper (V^3.5):
#: the lower exponent gives the faster crest less credit, never more
SPEED_EXPONENT = 2.0
#: a crossing's own impacts lie within this of each other: landing 0.23-0.35 m past the tip
#: (thesis 2.4.2, 3.3.2), nose-slope irregularities from ~0.33 to ~0.5 m (5.2.2, 5.4.3)
CLUSTER_M = 0.3
#: two crests are distinct impacts when SAWP[band1] between them falls below this fraction of the
#: smaller one (an impact's ringing decays with shallow valleys, >= 0.51 in the FE model at 1-25
#: m/s except its trailing after-response 12-15 ms past the landing, down to 0.40: that crest is
#: told by its pulse, `IMPACT_PEAK_FRACTION`; a landing and an irregularity 0.12-0.17 m apart fall
#: below 0.1, 0.07 m apart (type 1 and type 2 combined, trailing) below 0.36)
DISTINCT_VALLEY = 0.45
#: the landing counts from this fraction of its crossing's best crest (down to 0.07 at 4 m/s in
#: the FE model: the irregularity's response is then in band 1, the landing's weak)
LANDING_FRACTION = 0.05
#: a distinct crest outside the chosen crossing scoring this fraction of the best is a rival
RIVAL_RATIO = 0.5
#: a peak is "major" from this fraction of the largest |ABA| peak (thesis 4.3.1: windows aligned on
#: "the first major peak"): `assess.impact_onset` within an impact's response; and a crest nearer
#: the tip than the best one whose pulse (`ImpactPulse`) reaches this fraction of the best's is an
#: impact of its own (FE landings after an irregularity that out-ranks them: 0.51-2.1; trailing
#: after-response crests 0.20-0.39, with a route's background too)
IMPACT_PEAK_FRACTION = 0.5
#: ... as is one whose pulse per band-1 amplitude (pulse / sqrt(SAWP[band1]) at the crest) reaches
#: this fraction of the best's: an impact is a 1-2 ms contact-force pulse exciting 150-3000 Hz, its
#: ringing is band-limited (thesis 4.2.2), so a smaller impact of the same kind keeps its ratio
#: (FE landings: >= 0.89 with a route's background)
IMPULSIVE = 0.9
#: ... while one neither major nor reaching this fraction is ringing (FE after-response crests:
#: 0.39-0.48, 0.59-0.75 with a route's background); in between the landing is ambiguous
RINGING = 0.8
#: a crest is an impact, not noise, from this many times the median crest height in the search
#: range (most crests there are the background's; near a stand-still the window's median SAWP is
#: the quiet stop's, so the caller's contrast alone lets background crests through)
NOISE_CRESTS = 4.0
#: speeds below this are taken as it (stand-still cuts join samples of zero odometer rate)
MIN_SPEED_MPS = 0.5
#: the speed at a sample is the odometer rate averaged over this [s]
SPEED_SPAN_S = 0.01


@dataclass(frozen=True)
class LandingAxis:
    """What the landing rule needs of a window besides its SAWP: the distance run at every sample
    (`distance_m`, + in the running direction, any origin, e.g. a Passage's from the nose tip) and
    whether the wheel runs over the nose tip before it lands (`facing`, thesis 4.3.2), which says on
    which side of the crossing's crests the landing is (facing: the earliest, trailing: the last)."""
    distance_m: np.ndarray
    facing: bool

    @classmethod
    def constant_speed(cls, n: int, fs_hz: float, speed_mps: float, facing: bool) -> LandingAxis:
        """The axis of an n-sample window run over at a constant `speed_mps`."""
        if not (math.isfinite(speed_mps) and speed_mps > 0):
            raise ValueError(f'a landing axis needs a speed > 0, got {speed_mps!r}')
        return cls(np.arange(n) * (float(speed_mps) / float(fs_hz)), bool(facing))


@dataclass(frozen=True)
class ImpactPrior:
    """Where the impact is expected: `distance_m` of every sample of the window from the nose tip
    (+ in the running direction), the expected impact there (`expected_m`: + facing, - trailing)
    and its 1-sigma; a candidate landing's SAWP[band1] must reach `min_crest` (the caller's own
    test of an impact, e.g. a contrast over the window's median)."""
    distance_m: np.ndarray
    expected_m: float
    sigma_m: float
    min_crest: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.expected_m) and self.sigma_m > 0 and math.isfinite(self.sigma_m)):
            raise ValueError(f'impact prior needs a finite expected position and sigma > 0, got '
                             f'{self.expected_m!r}, {self.sigma_m!r}')

    def over(self, index: np.ndarray, new_index: np.ndarray) -> ImpactPrior:
        """The same prior for the samples `new_index`, its distances interpolated from those at `index`."""
        return dataclasses.replace(self, distance_m=np.interp(new_index, index, self.distance_m))

    @property
    def axis(self) -> LandingAxis:
        """The window's axis; the landing is expected past the tip (facing) or before it (trailing)."""
        return LandingAxis(self.distance_m, self.expected_m >= 0)


@dataclass(frozen=True)
class ImpactPulse:
    """The window's broadband |ABA| (`assess.impact_pulse`: the contact-force pulse's band, one value
    per sample) and how far a SAWP[band1] crest lags its impact (`lag` samples): a crest's pulse is
    the largest value within the lag before it, where `assess.impact_onset` finds the impact."""
    envelope: np.ndarray
    lag: int


@dataclass(frozen=True)
class CrestChoice:
    crest: int          # the landing's SAWP[band1] crest
    rival: bool         # another crest may be the landing: a distinct crest elsewhere is not clearly
                        # out-ranked, or one nearer the tip is neither clearly an impact nor ringing


def speed_mps(distance_m: np.ndarray, fs_hz: float, at: np.ndarray | None = None) -> np.ndarray:
    """Speed at every sample (or at the samples `at` only) from the distance per sample: |central
    difference| x fs averaged over SPEED_SPAN_S centred on the sample, the ends continued flat
    (the `uniform_filter1d(mode='nearest')` of the gradient, evaluated only where asked)."""
    x = np.ascontiguousarray(distance_m, dtype=np.float64)
    at = np.arange(x.size) if at is None else np.asarray(at, dtype=np.int64)
    if x.size < 2 or at.size == 0:
        return np.full(at.shape, MIN_SPEED_MPS)
    return _speed_at(x, float(fs_hz), _speed_half(fs_hz), np.ascontiguousarray(at))


def _speed_half(fs_hz: float) -> int:
    """Half the odd length of the SPEED_SPAN_S running mean [samples]."""
    return max(1, int(round(SPEED_SPAN_S * fs_hz)) | 1) // 2


# compiled for these argument types when the module is imported (from the cache after the first
# time, ~0.3 s; `tools/setup.sh` imports it once), so a node never stalls on its first window
_F32, _F64, _I64 = types.float32[::1], types.float64[::1], types.int64[::1]


@njit([(_F64, types.float64, types.int64, _I64)], cache=True)
def _speed_at(x: np.ndarray, fs_hz: float, half: int, at: np.ndarray) -> np.ndarray:
    """`speed_mps` at the samples `at` (x: 2 or more samples): np.gradient's central differences,
    |.| x fs, summed left to right from the first sample's window as np.cumsum does, so the
    result is NumPy's running mean bit for bit."""
    n = x.size
    first, last = at.min(), at.max()
    a = max(first - half - 1, 0)
    b = min(last + half + 2, n)
    v = np.empty(b - a)
    for i in range(1, b - a - 1):
        v[i] = abs((x[a + i + 1] - x[a + i - 1]) / 2.0) * fs_hz
    v[0] = abs(x[a + 1] - x[a]) * fs_hz
    v[b - a - 1] = abs(x[b - 1] - x[b - 2]) * fs_hz
    span = last - first + 2 * half + 1
    c = np.empty(span + 1)
    c[0] = 0.0
    for i in range(span):
        c[i + 1] = c[i] + v[min(max(first - half + i, 0), n - 1) - a]
    out = np.empty(at.size)
    for i in range(at.size):
        k = at[i] - first
        out[i] = max((c[k + 2 * half + 1] - c[k]) / (2 * half + 1), MIN_SPEED_MPS)
    return out


@njit(cache=True)
def _distinct(b1: np.ndarray, i: int, j: int) -> bool:
    lo, hi = (i, j) if i < j else (j, i)
    return float(b1[lo:hi + 1].min()) <= DISTINCT_VALLEY * min(float(b1[i]), float(b1[j]))


@njit([(b, _I64, _F64, _F64, types.boolean[::1], types.int64, types.int64) for b in (_F32, _F64)], cache=True)
def _rival(b1: np.ndarray, peaks: np.ndarray, x: np.ndarray, odds: np.ndarray, impact: np.ndarray, best: int,
           landing: int) -> bool:
    """Whether an impact crest outside the chosen crossing (farther than CLUSTER_M from its best
    crest `peaks[best]`) has odds of RIVAL_RATIO of the chosen ones and is distinct from it."""
    top = peaks[best]
    chosen = max(odds[best], odds[landing])
    for i in range(peaks.size):
        if (odds[i] >= RIVAL_RATIO * chosen and impact[i] and not abs(x[peaks[i]] - x[top]) <= CLUSTER_M
                and _distinct(b1, peaks[i], top)):
            return True
    return False


@dataclass(frozen=True)
class _Crests:
    peaks: np.ndarray       # the SAWP[band1] crests in the search range
    score: np.ndarray       # their speed-normalised SAWP
    impact: np.ndarray      # which are impacts, not noise
    best: int               # index into peaks of the best score
    landing: int            # index into peaks of the landing
    ambiguous: bool         # a crest nearer the tip than it is neither clearly an impact nor ringing


def _crests(b1: np.ndarray, lo: int, hi: int, fs_hz: float, axis: LandingAxis | None,
            min_crest: float, pulse: ImpactPulse | None = None) -> _Crests | None:
    """The crests of [lo, hi) and the landing among them (rules in the module docstring; `pulse`
    None: every impact crest's pulse counts as major); None if SAWP[band1] has no crest there."""
    if axis is not None and np.shape(axis.distance_m) != b1.shape:
        raise ValueError(f'landing axis has {np.size(axis.distance_m)} distances for a window of {b1.size} samples')
    if pulse is not None and np.shape(pulse.envelope) != b1.shape:
        raise ValueError(f'impact pulse has {np.size(pulse.envelope)} values for a window of {b1.size} samples')
    x = np.zeros(0) if axis is None else np.ascontiguousarray(axis.distance_m, dtype=np.float64)
    y = np.zeros(0) if pulse is None else np.ascontiguousarray(pulse.envelope, dtype=np.float64)
    peaks, score, impact, best, landing, ambiguous = _crest_rules(
        _contiguous(b1), int(lo), int(hi), float(fs_hz), _speed_half(fs_hz), x,
        axis is not None, axis is not None and axis.facing, float(min_crest), y,
        0 if pulse is None else int(pulse.lag))
    return None if peaks.size == 0 else _Crests(peaks, score, impact, best, landing, ambiguous)


def _contiguous(b1: np.ndarray) -> np.ndarray:
    """SAWP[band1] as the compiled rules take it: contiguous float32 or float64 (other types as float64)."""
    b1 = np.asarray(b1)
    return np.ascontiguousarray(b1 if b1.dtype in (np.float32, np.float64) else b1.astype(np.float64))


@njit(cache=True)
def _local_maxima(y: np.ndarray) -> np.ndarray:
    """`scipy.signal.find_peaks(y)[0]`: every local maximum, a plateau's at its middle (its
    `_local_maxima_1d`, the same comparisons)."""
    out = np.empty(y.size // 2 + 1, np.int64)
    m, i, i_max = 0, 1, y.size - 1
    while i < i_max:
        if y[i - 1] < y[i]:
            ahead = i + 1
            while ahead < i_max and y[ahead] == y[i]:
                ahead += 1
            if y[ahead] < y[i]:
                out[m] = (i + ahead - 1) // 2
                m += 1
                i = ahead
        i += 1
    return out[:m]


@njit(cache=True)
def _pulse_at(y: np.ndarray, crest: int, lag: int) -> float:
    """The pulse of the impact whose SAWP[band1] crest is at `crest`: max y over [crest - lag, crest]."""
    return float(y[max(0, crest - lag):crest + 1].max())


@njit([(b, types.int64, types.int64, types.float64, types.int64, _F64, types.boolean, types.boolean, types.float64,
        _F64, types.int64) for b in (_F32, _F64)], cache=True)
def _crest_rules(b1: np.ndarray, lo: int, hi: int, fs_hz: float, half: int, x: np.ndarray, has_axis: bool,
                 facing: bool, min_crest: float, pulse: np.ndarray, lag: int):
    """`_crests`' rules compiled (NumPy's call overhead was most of their cost): (peaks, score,
    impact, best, landing, ambiguous), peaks empty if there is no crest; `pulse` empty: no pulse
    test. The arithmetic is NumPy's (`np.median`'s middle values, `** 2` as a square, first of
    equal maxima), so the choice is."""
    peaks = _local_maxima(b1[lo:hi]) + lo
    m = peaks.size
    height = np.empty(m)
    for i in range(m):
        height[i] = float(b1[peaks[i]])
    if m == 0:
        return peaks, height, np.zeros(0, np.bool_), 0, 0, False
    srt = np.sort(height)
    median = srt[m // 2] if m % 2 else (srt[m // 2 - 1] + srt[m // 2]) / 2
    impact = height >= max(min_crest, NOISE_CRESTS * median)
    if not has_axis:                    # speed taken as constant: the largest crest
        k = int(np.argmax(height))
        return peaks, height, impact, k, k, False
    speed = _speed_at(x, fs_hz, half, peaks) if x.size >= 2 else np.full(m, MIN_SPEED_MPS)
    score = np.empty(m)
    for i in range(m):
        score[i] = height[i] / speed[i] ** SPEED_EXPONENT
    k = int(np.argmax(score))
    best = peaks[k]
    # toward the tip from the best crest: facing toward smaller distances (earlier); the landing is
    # the farthest there that is distinct from the best and an impact of its own (the first of
    # equals); one farther that is neither that nor ringing makes it ambiguous
    toward = -1.0 if facing else 1.0
    top = _pulse_at(pulse, best, lag) if pulse.size else 0.0
    landing, farthest, unsure = k, 0.0, 0.0
    for i in range(m):
        ahead = (x[peaks[i]] - x[best]) * toward
        if not (ahead > 0 and ahead <= CLUSTER_M and score[i] >= LANDING_FRACTION * score[k] and impact[i]
                and _distinct(b1, peaks[i], best)):
            continue
        major, impulse = math.inf, math.inf         # without a pulse every impact crest is one
        if top > 0:
            major = _pulse_at(pulse, peaks[i], lag) / top
            impulse = major / math.sqrt(height[i] / height[k]) if height[i] > 0 and height[k] > 0 else 0.0
        if major >= IMPACT_PEAK_FRACTION or impulse >= IMPULSIVE:
            if ahead > farthest:
                landing, farthest = i, ahead
        elif impulse >= RINGING:
            unsure = max(unsure, ahead)
    return peaks, score, impact, k, landing, unsure > farthest


def landing_crest(b1: np.ndarray, lo: int, hi: int, fs_hz: float, axis: LandingAxis | None,
                  pulse: ImpactPulse | None = None) -> CrestChoice:
    """The landing's SAWP[band1] crest in [lo, hi) without a prior (rules in the module docstring;
    `axis` None: the largest crest), rival if the landing is ambiguous (no rival elsewhere: there
    is no prior to judge one). A range where SAWP[band1] is monotone gives its maximum, at an edge
    (the impact's response is cut; the caller's window is too short)."""
    c = _crests(b1, lo, hi, fs_hz, axis, 0.0, pulse)
    if c is None:
        return CrestChoice(lo + int(np.argmax(b1[lo:hi])), False)
    return CrestChoice(int(c.peaks[c.landing]), c.ambiguous)


def choose_crest(b1: np.ndarray, lo: int, hi: int, fs_hz: float, prior: ImpactPrior,
                 pulse: ImpactPulse | None = None) -> CrestChoice:
    """The landing's SAWP[band1] crest in [lo, hi) (`landing_crest` on the prior's axis) and
    whether another crest may be the landing: an ambiguous landing, or a rival crest elsewhere not
    clearly out-ranked, judged by the prior."""
    c = _crests(b1, lo, hi, fs_hz, prior.axis, prior.min_crest, pulse)
    if c is None:                       # monotone in the range: its edge (the caller flags it)
        return CrestChoice(lo + int(np.argmax(b1[lo:hi])), False)
    x = np.ascontiguousarray(prior.distance_m, dtype=np.float64)
    z = (x[c.peaks] - prior.expected_m) / prior.sigma_m
    odds = c.score * np.exp(-0.5 * z * z)                 # NumPy's exp (its SIMD one may differ from libm's)
    rival = c.ambiguous or _rival(_contiguous(b1), c.peaks, x, odds, c.impact, c.best, c.landing)
    return CrestChoice(int(c.peaks[c.landing]), bool(rival))
