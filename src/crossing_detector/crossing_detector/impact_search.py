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
- the ringing after an impact: a crest on its decay, with no deep valley before it.

So every crest is scored by its SAWP normalised for the speed it was run over at (the dynamic
contact force of a dip of given angle, and the ABA it excites, grow about linearly with speed,
thesis 2.4 / docs/fe-model.md; SAWP is a power: V^2); the best crest's crossing is then searched
toward the nose tip for a distinct crest (a valley below `DISTINCT_VALLEY` of it) within
`CLUSTER_M` that is an impact, not noise: the landing is the one nearest the tip. The choice rests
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
from scipy.signal import find_peaks

#: SAWP grows like V^2 (a dip's impact velocity and force grow like V; SAWP is their square);
#: the thesis's trailing band-1 growth (+127-165 % for 28 -> 36 km/h, 4.3.2) is steeper (V^3.5):
#: the lower exponent gives the faster crest less credit, never more
SPEED_EXPONENT = 2.0
#: a crossing's own impacts lie within this of each other: landing 0.23-0.35 m past the tip
#: (thesis 2.4.2, 3.3.2), nose-slope irregularities from ~0.33 to ~0.5 m (5.2.2, 5.4.3)
CLUSTER_M = 0.3
#: two crests are distinct impacts when SAWP[band1] between them falls below this fraction of the
#: smaller one (an impact's ringing decays with shallow valleys, >= 0.51 in the FE model at 1-25
#: m/s except repaired trailing at 13-19 m/s, 0.40-0.57: below this at 15.5-19 m/s, where its crest
#: 12-15 ms after the landing is taken for it, docs/localizer.md "Probe routes"; a landing and an
#: irregularity 0.12-0.17 m apart fall below 0.1, 0.07 m apart (type 1 and type 2 combined,
#: trailing) below 0.36)
DISTINCT_VALLEY = 0.45
#: the landing counts from this fraction of its crossing's best crest (down to 0.07 at 4 m/s in
#: the FE model: the irregularity's response is then in band 1, the landing's weak)
LANDING_FRACTION = 0.05
#: a distinct crest outside the chosen crossing scoring this fraction of the best is a rival
RIVAL_RATIO = 0.5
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
class CrestChoice:
    crest: int          # the landing's SAWP[band1] crest
    rival: bool         # a distinct crest elsewhere is not clearly out-ranked


def speed_mps(distance_m: np.ndarray, fs_hz: float, at: np.ndarray | None = None) -> np.ndarray:
    """Speed at every sample (or at the samples `at` only) from the distance per sample: |central
    difference| x fs averaged over SPEED_SPAN_S centred on the sample, the ends continued flat
    (the `uniform_filter1d(mode='nearest')` of the gradient, evaluated only where asked)."""
    x = np.asarray(distance_m, dtype=np.float64)
    at = np.arange(x.size) if at is None else np.asarray(at, dtype=np.int64)
    if x.size < 2 or at.size == 0:
        return np.full(at.shape, MIN_SPEED_MPS)
    half = max(1, int(round(SPEED_SPAN_S * fs_hz)) | 1) // 2
    first, last = int(at.min()), int(at.max())
    a, b = max(first - half - 1, 0), min(last + half + 2, x.size)   # the gradient's span, one sample more
    seg = x[a:b]
    v = np.empty(seg.size)                           # np.gradient's, without its generality
    v[1:-1] = (seg[2:] - seg[:-2]) / 2.0
    v[0], v[-1] = seg[1] - seg[0], seg[-1] - seg[-2]
    v = np.abs(v) * fs_hz
    w = v[np.clip(np.arange(first - half, last + half + 1), 0, x.size - 1) - a]
    c = np.concatenate(([0.0], np.cumsum(w)))
    k = at - first
    return np.maximum((c[k + 2 * half + 1] - c[k]) / (2 * half + 1), MIN_SPEED_MPS)


def _distinct(b1: np.ndarray, i: int, j: int) -> bool:
    lo, hi = (i, j) if i < j else (j, i)
    return float(b1[lo:hi + 1].min()) <= DISTINCT_VALLEY * min(float(b1[i]), float(b1[j]))


@dataclass(frozen=True)
class _Crests:
    peaks: np.ndarray       # the SAWP[band1] crests in the search range
    score: np.ndarray       # their speed-normalised SAWP
    impact: np.ndarray      # which are impacts, not noise
    best: int               # index into peaks of the best score
    landing: int            # index into peaks of the landing


def _crests(b1: np.ndarray, lo: int, hi: int, fs_hz: float, axis: LandingAxis | None,
            min_crest: float) -> _Crests | None:
    """The crests of [lo, hi) and the landing among them (rules in the module docstring); None if
    SAWP[band1] has no crest there."""
    if axis is not None and np.shape(axis.distance_m) != b1.shape:
        raise ValueError(f'landing axis has {np.size(axis.distance_m)} distances for a window of {b1.size} samples')
    peaks = find_peaks(b1[lo:hi])[0] + lo
    if peaks.size == 0:
        return None
    height = b1[peaks].astype(np.float64)
    impact = height >= max(min_crest, NOISE_CRESTS * float(np.median(height)))
    if axis is None:                    # speed taken as constant: the largest crest
        k = int(np.argmax(height))
        return _Crests(peaks, height, impact, k, k)
    x = np.asarray(axis.distance_m, dtype=np.float64)
    score = height / speed_mps(x, fs_hz, peaks) ** SPEED_EXPONENT
    k = int(np.argmax(score))
    best = int(peaks[k])
    # toward the tip from the best crest: facing toward smaller distances (earlier)
    toward = -1.0 if axis.facing else 1.0
    ahead = (x[peaks] - x[best]) * toward
    near = np.flatnonzero((ahead > 0) & (ahead <= CLUSTER_M) & (score >= LANDING_FRACTION * score[k]) & impact)
    # the farthest toward the tip that is distinct from the best (the first of equals)
    farthest = near[np.argsort(-ahead[near], kind='stable')]
    landing = next((int(i) for i in farthest if _distinct(b1, int(peaks[i]), best)), k)
    return _Crests(peaks, score, impact, k, landing)


def landing_crest(b1: np.ndarray, lo: int, hi: int, fs_hz: float, axis: LandingAxis | None) -> int:
    """The landing's SAWP[band1] crest in [lo, hi) without a prior (rules in the module docstring;
    `axis` None: the largest crest). A range where SAWP[band1] is monotone gives its maximum, at an
    edge (the impact's response is cut; the caller's window is too short)."""
    c = _crests(b1, lo, hi, fs_hz, axis, 0.0)
    return lo + int(np.argmax(b1[lo:hi])) if c is None else int(c.peaks[c.landing])


def choose_crest(b1: np.ndarray, lo: int, hi: int, fs_hz: float, prior: ImpactPrior) -> CrestChoice:
    """The landing's SAWP[band1] crest in [lo, hi) (`landing_crest` on the prior's axis) and
    whether a rival crest elsewhere is not clearly out-ranked, judged by the prior."""
    c = _crests(b1, lo, hi, fs_hz, prior.axis, prior.min_crest)
    if c is None:                       # monotone in the range: its edge (the caller flags it)
        return CrestChoice(lo + int(np.argmax(b1[lo:hi])), False)
    x = np.asarray(prior.distance_m, dtype=np.float64)
    peaks, score, best = c.peaks, c.score, int(c.peaks[c.best])
    z = (x[peaks] - prior.expected_m) / prior.sigma_m
    odds = score * np.exp(-0.5 * z * z)
    own = np.abs(x[peaks] - x[best]) <= CLUSTER_M         # the chosen crossing's crests
    chosen = max(odds[c.best], odds[c.landing])
    rival = any(_distinct(b1, int(p), best) for p in peaks[(odds >= RIVAL_RATIO * chosen) & c.impact & ~own])
    return CrestChoice(int(peaks[c.landing]), bool(rival))
