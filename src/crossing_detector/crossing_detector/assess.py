"""Assessment of one passage window (thesis 5.2.1 eq. 5.1-5.3, 5.3.3): SAWP curves, impact,
normalization by gamma, and the type 1 / type 2 rules. ROS-free; the detector node and every
offline tool call this."""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit, types

from . import rules
from . import sawp as _sawp
from .impact_search import IMPACT_PEAK_FRACTION, ImpactPrior, ImpactPulse, LandingAxis, choose_crest, landing_crest
from .sawp import is_finite_number, require_gamma, require_positive


def _band_ok(band) -> bool:
    return (isinstance(band, tuple) and len(band) == 2 and all(is_finite_number(v) for v in band)
            and 0.0 < band[0] < band[1])


@dataclass(frozen=True)
class DetectorConfig:
    """Detector parameters; defaults are the thesis values (5.3.2, 5.3.3).

    dj: scale step in octaves, 1/12 (12 voices per octave: 7 scales in 230-350 Hz, 6 in 460-650 Hz).
    type2_min_separation_s: two band-2 peaks are distinct positions only if at least 6 ms apart;
      that is the e-folding width 2 sqrt(2) s of the longest band-2 wavelet (5.8 ms at 472 Hz),
      so one wavelet response never counts twice, while the thesis' arrow B, ~0.1 m after arrow A
      (Fig. 5.10/5.12), is 9 ms away even at the 40 km/h line speed.
    type2_min_prominence_ratio: a peak must rise above the valley to its neighbour by this fraction
      of its height (a beat ripple on one hump is not a second position).
    """
    band1_hz: tuple[float, float] = (230.0, 350.0)
    band2_hz: tuple[float, float] = (460.0, 650.0)
    dj: float = 1.0 / 12.0
    type1_band1_threshold: float = 1.0
    type1_band2_threshold: float = 0.6
    type2_band2_threshold: float = 0.3
    type2_min_separation_s: float = 0.006
    type2_min_prominence_ratio: float = 0.5

    def __post_init__(self) -> None:
        for name in ('band1_hz', 'band2_hz'):
            band = getattr(self, name)
            if isinstance(band, list):
                band = tuple(band)
                object.__setattr__(self, name, band)
            if not _band_ok(band):
                raise ValueError(f'{name} must be two finite frequencies 0 < f1 < f2 [Hz], got {band!r}')
        for f in dataclasses.fields(self):
            if f.name.endswith('_hz'):
                continue
            require_positive(f.name, getattr(self, f.name))
        if self.dj > 1.0:
            raise ValueError(f'dj must be at most 1 octave, got {self.dj}')
        if self.type2_min_prominence_ratio > 1.0:
            raise ValueError(f'type2_min_prominence_ratio must be in (0, 1], got {self.type2_min_prominence_ratio}')
        for band in (self.band1_hz, self.band2_hz):
            _sawp.band_scales_s(band, self.dj)      # raises if no scale lies in the band

    @property
    def bands_hz(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return (self.band1_hz, self.band2_hz)

    @classmethod
    def from_dict(cls, d: dict) -> DetectorConfig:
        if not isinstance(d, dict):
            raise ValueError(f'detector configuration must be a mapping, got {type(d).__name__}')
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ValueError(f'unknown detector parameter(s) {unknown}; known: {sorted(names)}')
        kwargs: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
        return cls(**kwargs)

    def to_dict(self) -> dict:
        return {f.name: list(getattr(self, f.name)) if f.name.endswith('_hz') else getattr(self, f.name)
                for f in dataclasses.fields(self)}


DEFAULT_CONFIG = DetectorConfig()


@dataclass
class Assessment:
    """Result for one window. When `calibrated` is False (gamma unknown) the curves are the RAW
    SAWP [(m/s^2)^2], both verdicts False, severities 0: callers report "not calibrated".
    `landing_ambiguous`: the impact was searched in the window and another crest nearer the nose
    tip may be the landing (`impact_search.CrestChoice.rival`); the rules are read at the kept
    crest (the larger SAWP: a detection stands), but a False verdict is no "healthy": callers
    report the landing ambiguous. False when the caller gives the impact."""
    impact_index: int                 # the impact (window origin)
    crest_index: int                  # SAWP[band1] crest of its response: the values "at the impact" are read here
    sawp_band1: np.ndarray            # SAWP[band1] / gamma (eq. 5.3), float32, one value per sample
    sawp_band2: np.ndarray            # SAWP[band2] / gamma (thesis 5.3.2: same gamma as band 1)
    sawp_band1_at_impact: float
    sawp_band2_at_impact: float
    type1_detected: bool
    type1_severity: float
    type2_detected: bool
    type2_severity: float
    type2_indices: list[int]
    calibrated: bool
    gamma: float | None
    fs_hz: float = float('nan')
    config: DetectorConfig = field(default_factory=DetectorConfig)
    landing_ambiguous: bool = False

    @property
    def raw_band1_at_impact(self) -> float:
        return self.sawp_band1_at_impact * (self.gamma if self.calibrated and self.gamma is not None else 1.0)

    @property
    def raw_band2_at_impact(self) -> float:
        return self.sawp_band2_at_impact * (self.gamma if self.calibrated and self.gamma is not None else 1.0)

    def to_dict(self) -> dict:
        """The JSON object of `crossing-diagnose --json` (issue 3). Normalized values are null
        when not calibrated; the raw SAWP at the impact is always given [(m/s^2)^2]."""
        cal = self.calibrated
        return {
            'impact_index': int(self.impact_index),
            'crest_index': int(self.crest_index),
            'sawp_230_350_at_impact': float(self.sawp_band1_at_impact) if cal else None,
            'sawp_460_650_at_impact': float(self.sawp_band2_at_impact) if cal else None,
            'raw_sawp_230_350_at_impact': float(self.raw_band1_at_impact),
            'raw_sawp_460_650_at_impact': float(self.raw_band2_at_impact),
            'type1': {'detected': bool(self.type1_detected), 'severity': float(self.type1_severity)},
            'type2': {'detected': bool(self.type2_detected),
                      'positions': [int(i) for i in self.type2_indices],
                      'severity': float(self.type2_severity)},
            'calibrated': bool(cal),
            'landing_ambiguous': bool(self.landing_ambiguous),
            'gamma': None if self.gamma is None else float(self.gamma),
            'parameters': {'fs_hz': float(self.fs_hz), 'window_samples': int(self.sawp_band1.size),
                           **self.config.to_dict()},
        }


def sawp_curves(aba: np.ndarray, fs_hz: float, config: DetectorConfig = DEFAULT_CONFIG
                ) -> tuple[np.ndarray, np.ndarray]:
    """Raw SAWP in band 1 and band 2 [(m/s^2)^2], one value per sample (eq. 5.2).

    Raises ValueError on empty, non-1-D, non-finite or too short windows and too low sample rates.
    """
    out = _sawp_of(aba, fs_hz, config, config.bands_hz)
    return out[0], out[1]


def sawp_band1(aba: np.ndarray, fs_hz: float, config: DetectorConfig = DEFAULT_CONFIG) -> np.ndarray:
    """Raw SAWP in band 1 alone: the same values as `sawp_curves(...)[0]` (both bands set the FFT
    length and the blocks' margins), at about half the cost."""
    return _sawp_of(aba, fs_hz, config, (config.band1_hz,))[0]


def _sawp_of(aba: np.ndarray, fs_hz: float, config: DetectorConfig, bands: tuple) -> np.ndarray:
    x = _sawp.validate_signal(aba, fs_hz, config.bands_hz, config.dj)
    out = _sawp.sawp_blocked(x, float(fs_hz), bands, config.dj, dtype='float32', plan_bands_hz=config.bands_hz)
    if not math.isfinite(float(out.sum())) and not np.isfinite(out).all():     # the count only if the sum is not
        raise ValueError('SAWP is not finite (the window overflows the wavelet transform)')
    return out


def _search_range(search: tuple[int, int] | None, n: int) -> tuple[int, int]:
    lo, hi = (0, n) if search is None else (int(search[0]), int(search[1]))
    lo, hi = max(lo, 0), min(hi, n)
    if hi <= lo:
        raise ValueError(f'impact search range {search} is empty for a window of {n} samples')
    return lo, hi


#: band of the impact's transient: a contact-force pulse of 1-2 ms (the hammer's 2 ms, thesis 4.4)
#: exciting the rail and its superstructure at 150-3000 Hz (thesis 4.2.2); below it the quasi-static
#: load and the substructure's slow response. Zero-phase boxcars (no delay): minus the running mean
#: over 1/100 Hz, then the running mean over 1/2000 Hz.
IMPACT_BAND_HZ = (100.0, 2000.0)


@functools.lru_cache(maxsize=16)
def crest_lag_bound_samples(fs_hz: float, config: DetectorConfig = DEFAULT_CONFIG) -> int:
    """How far the SAWP[band1] crest can lag the impact: the e-folding half-width sqrt(2) s of the
    longest band-1 wavelet's power envelope (a ringing decaying within it moves the crest less)."""
    s_max = float(_sawp.band_scales_s(config.band1_hz, config.dj).max())
    return max(1, int(math.ceil(math.sqrt(2.0) * s_max * fs_hz)))


def _odd(n: float) -> int:
    return max(1, int(round(n)) | 1)


def _impact_band(fs_hz: float) -> tuple[int, int]:
    """The running-mean lengths of IMPACT_BAND_HZ's high pass and low pass [samples, odd]."""
    return _odd(fs_hz / IMPACT_BAND_HZ[0]), _odd(fs_hz / IMPACT_BAND_HZ[1])


def impact_pulse(aba: np.ndarray, fs_hz: float, config: DetectorConfig = DEFAULT_CONFIG,
                 search: tuple[int, int] | None = None) -> ImpactPulse:
    """The window's |ABA| in IMPACT_BAND_HZ (the contact-force pulse's band, `impact_onset`'s
    signal) with the crest lag bound: what `impact_search` needs to tell a crest's own impact from
    the ringing of an earlier one (thesis 4.2.2). With a `search` range [lo, hi) only what the
    crests there read (from lo minus the lag bound; the same values), zero elsewhere."""
    n_hp, n_lp = _impact_band(fs_hz)
    lag = crest_lag_bound_samples(fs_hz, config)
    x = np.asarray(aba)
    lo, hi = (0, x.size) if search is None else (max(0, search[0] - lag), min(x.size, search[1]))
    margin = n_hp // 2 + n_lp // 2 + 1            # the filtered values in [lo, hi) do not feel the cut
    a, b = max(0, lo - margin), min(x.size, hi + margin)
    out = np.zeros(x.size)
    out[lo:hi] = _band_abs(np.ascontiguousarray(x[a:b], dtype=np.float64), n_hp, n_lp)[lo - a:hi - a]
    return ImpactPulse(out, lag)


def impact_onset(aba: np.ndarray, fs_hz: float, crest: int, config: DetectorConfig = DEFAULT_CONFIG) -> int:
    """The impact whose SAWP[band1] crest is at `crest`: the first major peak of |ABA| in
    IMPACT_BAND_HZ within the crest's lag bound before it (thesis 4.3.1 Fig. 4.7, 5.3.1 Fig. 5.9:
    measured windows are aligned on "the crest of the first major peak", arrow A).

    Why not the crest itself: SAWP[band1] is the band's energy smoothed by the wavelets' power
    envelopes (eq. 5.2, several ms long at 230 Hz). They are symmetric, but the ringing the impact
    excites decays after it, so the crest lags the impact by a time set by the band's damping and
    the wavelet width (1-3 ms, i.e. 0.03-0.07 m at 25 m/s), not by where the wheel landed. The
    broadband ABA follows the contact-force pulse without that lag; its first peak reaching
    IMPACT_PEAK_FRACTION of the largest before the crest is the impact.
    """
    lag = crest_lag_bound_samples(fs_hz, config)
    n_hp, n_lp = _impact_band(fs_hz)
    x = np.asarray(aba)
    lo, hi = max(0, crest - lag), min(x.size, crest + 1)
    margin = n_hp // 2 + n_lp // 2 + 1            # the filtered values in [lo, hi) do not feel the cut
    a, b = max(0, lo - margin), min(x.size, hi + margin)
    if hi - lo < 3:
        return crest
    j = _first_major_peak(np.ascontiguousarray(x[a:b], dtype=np.float64), n_hp, n_lp, lo - a, hi - a,
                          IMPACT_PEAK_FRACTION)
    return crest if j < 0 else lo + j


@njit(cache=True)
def _running_mean(x: np.ndarray, size: int) -> np.ndarray:
    """`scipy.ndimage.uniform_filter1d(x, size, mode='nearest')` (centred, odd size, the ends
    continued flat), as SciPy computes it: a running sum, each value divided by the size."""
    n, s1 = x.size, size // 2
    out = np.empty(n)
    total = 0.0
    for i in range(-s1, size - s1):
        total += x[min(max(i, 0), n - 1)]
    out[0] = total / size
    for i in range(1, n):
        total += x[min(i + size - s1 - 1, n - 1)] - x[max(i - s1 - 1, 0)]
        out[i] = total / size
    return out


# compiled when the module is imported (from the cache after the first time)
@njit([(types.float64[::1], types.int64, types.int64)], cache=True)
def _band_abs(seg: np.ndarray, n_hp: int, n_lp: int) -> np.ndarray:
    """|seg| band-passed: minus its running mean over `n_hp`, then its running mean over `n_lp`
    (zero phase)."""
    return np.abs(_running_mean(seg - _running_mean(seg, n_hp), n_lp))


@njit([(types.float64[::1], types.int64, types.int64, types.int64, types.int64, types.float64)], cache=True)
def _first_major_peak(seg: np.ndarray, n_hp: int, n_lp: int, lo: int, hi: int, fraction: float) -> int:
    """Index in [lo, hi) of the first local maximum of the band-passed |seg| (`_band_abs`) reaching
    `fraction` of its largest value there, relative to lo; its largest if none is; -1 if it is 0
    throughout."""
    y = _band_abs(seg, n_hp, n_lp)[lo:hi]
    top = y.max()
    if not top > 0:
        return -1
    for i in range(1, y.size - 1):
        if y[i] >= fraction * top and y[i] > y[i - 1] and y[i] >= y[i + 1]:
            return i
    return int(np.argmax(y))


def find_impact(aba: np.ndarray, fs_hz: float, config: DetectorConfig = DEFAULT_CONFIG,
                search: tuple[int, int] | None = None, band1: np.ndarray | None = None,
                prior: ImpactPrior | None = None, axis: LandingAxis | None = None) -> int:
    """Index of the wheel-crossing impact (`locate_impact` without its rival flag)."""
    return locate_impact(aba, fs_hz, config, search, band1, prior, axis)[0]


def locate_impact(aba: np.ndarray, fs_hz: float, config: DetectorConfig = DEFAULT_CONFIG,
                  search: tuple[int, int] | None = None, band1: np.ndarray | None = None,
                  prior: ImpactPrior | None = None, axis: LandingAxis | None = None) -> tuple[int, bool]:
    """(index of the wheel-crossing impact, whether another crest may be the landing: a rival
    crest not clearly out-ranked, or an ambiguous landing, `impact_search.CrestChoice`).

    The SAWP[band1] crest of the landing within [lo, hi) finds the impact's response (issue 3,
    thesis 5.2.1), one rule for every caller (`impact_search`, issue 16: a faster weld, a
    low-speed nose-slope irregularity, an after-response crest without a pulse of its own, judged
    on the window's `impact_pulse`): with a `prior` (the localizer: the distance of every sample
    from the nose tip and where the impact is expected, which also judges rivals), or on the
    window's own distance `axis` (no rival elsewhere), or without either the largest crest (speed
    and direction unknown); `impact_onset` places the impact in it (issue 16).
    `band1`: the window's SAWP[band1] if the caller has it already (`sawp_band1(aba)`)."""
    if band1 is None:
        band1 = sawp_band1(aba, fs_hz, config)
    elif band1.shape != np.shape(aba):
        raise ValueError(f'band1 has {band1.size} values for a window of {np.size(aba)} samples')
    lo, hi = _search_range(search, band1.size)
    if prior is not None and axis is not None:
        raise ValueError('give an impact prior or a landing axis, not both (the prior has its axis)')
    # the pulse judges crests toward the tip, so only a search on a distance axis reads it
    pulse = impact_pulse(aba, fs_hz, config, (lo, hi)) if prior is not None or axis is not None else None
    choice = (landing_crest(band1, lo, hi, fs_hz, axis, pulse) if prior is None
              else choose_crest(band1, lo, hi, fs_hz, prior, pulse))
    return impact_onset(aba, fs_hz, choice.crest, config), choice.rival


def sawp_crest(b1: np.ndarray, impact_index: int, fs_hz: float, config: DetectorConfig = DEFAULT_CONFIG) -> int:
    """The SAWP[band1] crest of the response an impact starts: the largest value within the lag
    bound after it. The SAWP values "at the impact" of eq. 5.3 and the rules of 5.3.3 are read
    there (a crest given as the impact, as before issue 16, is its own crest)."""
    hi = min(b1.size, impact_index + crest_lag_bound_samples(fs_hz, config) + 1)
    return impact_index + int(np.argmax(b1[impact_index:hi]))


def nominal_reference(aba: np.ndarray, fs_hz: float, config: DetectorConfig = DEFAULT_CONFIG,
                      impact_index: int | None = None, axis: LandingAxis | None = None) -> tuple[float, float]:
    """Raw SAWP[band1] (gamma of eq. 5.3, thesis 5.3.2) and SAWP[band2] of a nominal window at
    its impact [(m/s^2)^2] (read at the crest of the impact's response, `sawp_crest`; the impact
    found as in `assess_window`). ValueError if that impact's landing is ambiguous: its kept crest
    errs toward the larger SAWP, and a gamma too large would make every window normalized by it
    look healthier."""
    b1, b2 = sawp_curves(aba, fs_hz, config)
    _, i, ambiguous = _crest_of(aba, b1, fs_hz, config, impact_index, axis)
    if ambiguous:
        raise ValueError('nominal window\'s landing is ambiguous (another crest nearer the nose tip may be it); '
                         'give its impact index')
    g = float(b1[i])
    if not g > 0:
        raise ValueError(f'nominal window has no band-1 energy at its impact (SAWP = {g})')
    return g, max(float(b2[i]), float(np.finfo(np.float32).tiny))


def nominal_gamma(aba: np.ndarray, fs_hz: float, config: DetectorConfig = DEFAULT_CONFIG,
                  impact_index: int | None = None, axis: LandingAxis | None = None) -> float:
    """gamma of eq. 5.3: the raw SAWP[band1] of a nominal window at its impact (thesis 5.3.2)."""
    return nominal_reference(aba, fs_hz, config, impact_index, axis)[0]


def _crest_of(aba: np.ndarray, b1: np.ndarray, fs_hz: float, config: DetectorConfig,
              impact_index: int | None, axis: LandingAxis | None) -> tuple[int, int, bool]:
    """(impact, SAWP[band1] crest of its response, whether the landing is ambiguous): found in the
    window (the landing on `axis`, `landing_crest`), or from a given impact (never ambiguous)."""
    if impact_index is None:
        choice = landing_crest(b1, 0, b1.size, fs_hz, axis, None if axis is None else impact_pulse(aba, fs_hz, config))
        return impact_onset(aba, fs_hz, choice.crest, config), choice.crest, choice.rival
    i = _check_index(impact_index, b1.size)
    return i, sawp_crest(b1, i, fs_hz, config), False


def _check_index(i, n: int) -> int:
    if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n:
        raise ValueError(f'impact index {i!r} outside the window of {n} samples')
    return int(i)


def assess_window(aba: np.ndarray, fs_hz: float, gamma: float | None,
                  config: DetectorConfig = DEFAULT_CONFIG, impact_index: int | None = None,
                  axis: LandingAxis | None = None) -> Assessment:
    """SAWP curves, impact, normalization by gamma (eq. 5.3) and the rules of thesis 5.3.3.

    The SAWP values at the impact and the rules are read at the crest of the impact's response
    (`sawp_crest`); without `impact_index` the impact is found in the window by the landing rule
    the localizer uses (`find_impact`) on the window's distance `axis` (e.g. a Passage's:
    `LandingAxis(p.distance_m, p.direction == 'facing')`); without an axis the largest crest.
    An ambiguous landing sets `landing_ambiguous` (see `Assessment`).

    gamma None means "not calibrated": the raw curves are returned and nothing is detected.
    """
    if gamma is not None:
        gamma = require_gamma('gamma', gamma)
    b1, b2 = sawp_curves(aba, fs_hz, config)
    impact, i, ambiguous = _crest_of(aba, b1, fs_hz, config, impact_index, axis)
    calibrated = gamma is not None
    scale = 1.0 / gamma if gamma is not None else 1.0   # i.e. calibrated
    n1 = (b1 * scale).astype(np.float32)
    n2 = (b2 * scale).astype(np.float32)
    v1, v2 = float(b1[i] * scale), float(b2[i] * scale)
    if calibrated:
        t1 = rules.type1(v1, v2, config.type1_band1_threshold, config.type1_band2_threshold)
        sep = int(round(config.type2_min_separation_s * fs_hz))
        t2, extra = rules.type2(b2 * scale, i, config.type2_band2_threshold, sep,
                                config.type2_min_prominence_ratio)
    else:
        t1, t2, extra = rules.Verdict(False, 0.0), rules.Verdict(False, 0.0), []
    return Assessment(impact_index=impact, crest_index=i, sawp_band1=n1, sawp_band2=n2, sawp_band1_at_impact=v1,
                      sawp_band2_at_impact=v2, type1_detected=t1.detected, type1_severity=t1.severity,
                      type2_detected=t2.detected, type2_severity=t2.severity, type2_indices=extra,
                      calibrated=calibrated, gamma=gamma,
                      fs_hz=float(fs_hz), config=config, landing_ambiguous=ambiguous)
