"""One verdict per crossing and run from every instrumented wheel that passed it, with the
probability that the verdict is right (issue 15). ROS-free: the detector node and `crossing-batch`
both group their evaluated passages with `CrossingCollector`, so live and batch give the same
crossing verdicts.

Evidence of one wheel passage i (thesis 5.3.3, on the normalized SAWP of eq. 5.3):
    x1_i = ln SAWP[band1] at the impact, x2_i = ln SAWP[band2] at the impact,
    x3_i = ln of the highest distinct band-2 position besides the impact (`rules.type2_candidate`).
Its scatter comes from the calibration of its (type, direction, wheel): the log residuals of the
nominal references, made unbiased for the fitted parameters,
    s1_i = log_rms sqrt(n / dof),  s2_i = s3_i = band2_log_rms sqrt(n / (n - 1)),
(band 1's scatter stands in for band 2's when the file has none; when the calibration cannot
measure a scatter, dof < 1, the thesis's repeatability is used: 12 % amplitude dispersion at the
impact, Fig. 5.9, i.e. ln(1.12^2) in power).

Combination over the wheels (and, for the state over runs, over runs): for each k the
inverse-variance mean m_k = sum(x_ki / s_ki^2) / sum(1 / s_ki^2) with standard error
S_k = sum(1 / s_ki^2)^-1/2, widened by the Birge ratio sqrt(chi2_k / (n - 1)) when the wheels
disagree more than their scatter allows (chi2_k = sum((x_ki - m_k)^2 / s_ki^2) > n - 1). With a
flat prior on the crossing's noise-free log level, the level is N(m_k, S_k^2) a posteriori, so
    P(type 1) = Phi((m1 - ln T1) / S1) * Phi((m2 - ln T2) / S2)     (both thresholds, 5.3.3 step 1)
    P(type 2) = Phi((m3 - ln T3) / S3)                               (a second position, step 2)
with the detector's thresholds T1 = 1, T2 = 0.6, T3 = 0.3. The verdict has type 1 when
P(type 1) > 1/2 and type 2 when P(type 2) > 1/2; its confidence is the probability that both
parts are right, (P1 or 1 - P1) (P2 or 1 - P2). No assessed wheel: `not_assessed`, confidence 0.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Iterable, Sequence, cast

import numpy as np
from scipy.stats import norm

from . import rules
from .assess import DetectorConfig
from .calibration import Calibration
from .evaluation import ERROR, OK, STALE, WARN, Evaluation
from .passage import Passage

VERDICTS = ('nominal', 'type1', 'type2', 'type1+type2', 'not_assessed')
#: thesis 5.2.1 (Fig. 5.9): amplitude dispersion at the impact up to 12 % between repeated runs,
#: the scatter of ln SAWP (a power) when a calibration key cannot measure its own
REPEATABILITY_LOG_SIGMA = math.log(1.12 ** 2)
#: ln of a band-2 candidate when the curve has no second position (far below any threshold)
NO_CANDIDATE = 1e-6
Vec3 = tuple[float, float, float]   # the three log quantities (ln b1, ln b2, ln type-2 candidate)


@dataclass(frozen=True)
class WheelEvidence:
    """What one wheel passage says about its crossing (log values and their scatter)."""
    wheel: str
    channel_name: str
    assessed: bool
    message: str
    x: tuple[float, float, float] = (math.nan, math.nan, math.nan)   # ln b1, ln b2, ln type-2 candidate
    sigma: tuple[float, float, float] = (math.nan, math.nan, math.nan)


def wheel_sigmas(calibration: Calibration, passage: Passage) -> tuple[float, float, float]:
    """Scatter of ln b1, ln b2 and ln of the type-2 candidate for this passage's key (module doc)."""
    m = calibration.models[(passage.crossing_type, passage.direction, passage.wheel)]
    s1 = m.log_rms * math.sqrt(m.n_references / m.dof) if m.dof >= 1 and m.log_rms > 0 else REPEATABILITY_LOG_SIGMA
    if m.band2_log_rms is not None and m.n_references > 1 and m.band2_log_rms > 0:
        s2 = m.band2_log_rms * math.sqrt(m.n_references / (m.n_references - 1))
    else:
        s2 = s1
    return s1, s2, s2


def wheel_evidence(passage: Passage, evaluation: Evaluation, calibration: Calibration | None,
                   config: DetectorConfig) -> WheelEvidence:
    if not evaluation.assessed or calibration is None:
        return WheelEvidence(passage.wheel, passage.channel_name, False, evaluation.message)
    a = evaluation.assessment
    assert a is not None   # evaluation.assessed
    sep = int(round(config.type2_min_separation_s * a.fs_hz))
    cand = rules.type2_candidate(a.sawp_band2.astype(np.float64), a.crest_index, sep,
                                 config.type2_min_prominence_ratio)
    x = cast(Vec3, tuple(math.log(max(v, NO_CANDIDATE))
                         for v in (a.sawp_band1_at_impact, a.sawp_band2_at_impact, cand)))
    return WheelEvidence(passage.wheel, passage.channel_name, True, evaluation.message, x,
                         wheel_sigmas(calibration, passage))


@dataclass(frozen=True)
class Combined:
    """Posterior of the crossing's noise-free log levels: mean and standard error per quantity."""
    mean: tuple[float, float, float]
    stderr: tuple[float, float, float]
    n: int


def combine(xs: Sequence[Sequence[float]], sigmas: Sequence[Sequence[float]]) -> Combined:
    """Inverse-variance mean per quantity with the Birge-ratio widening (module doc)."""
    x, s = np.asarray(xs, dtype=float), np.asarray(sigmas, dtype=float)
    w = 1.0 / s ** 2
    mean = (w * x).sum(axis=0) / w.sum(axis=0)
    se = 1.0 / np.sqrt(w.sum(axis=0))
    n = x.shape[0]
    if n > 1:
        chi2 = (w * (x - mean) ** 2).sum(axis=0)
        se = se * np.sqrt(np.maximum(chi2 / (n - 1), 1.0))
    return Combined(cast(Vec3, tuple(float(v) for v in mean)), cast(Vec3, tuple(float(v) for v in se)), n)


class RunningCombination:
    """`combine` one item at a time from running sums (constant cost per item, so a crossing's
    state over thousands of runs stays linear): the same inverse-variance mean and standard error,
    the Birge widening from chi2 = sum(w x^2) - (sum(w x))^2 / sum(w)."""

    def __init__(self) -> None:
        self.n = 0
        self._w, self._wx, self._wxx = np.zeros(3), np.zeros(3), np.zeros(3)

    def add(self, x: Sequence[float], sigma: Sequence[float]) -> None:
        xa, w = np.asarray(x, dtype=float), 1.0 / np.asarray(sigma, dtype=float) ** 2
        self.n += 1
        self._w += w
        self._wx += w * xa
        self._wxx += w * xa * xa

    def combined(self) -> Combined:
        mean = self._wx / self._w
        se = 1.0 / np.sqrt(self._w)
        if self.n > 1:
            chi2 = np.maximum(self._wxx - self._wx * mean, 0.0)
            se = se * np.sqrt(np.maximum(chi2 / (self.n - 1), 1.0))
        return Combined(cast(Vec3, tuple(float(v) for v in mean)), cast(Vec3, tuple(float(v) for v in se)), self.n)


def probabilities(c: Combined, config: DetectorConfig) -> tuple[float, float]:
    """P(type 1), P(type 2) from the combined evidence (module doc)."""
    z = [(c.mean[k] - math.log(t)) / c.stderr[k] for k, t in enumerate(
        (config.type1_band1_threshold, config.type1_band2_threshold, config.type2_band2_threshold))]
    return float(norm.cdf(z[0]) * norm.cdf(z[1])), float(norm.cdf(z[2]))


def verdict_of(p1: float, p2: float) -> tuple[str, float]:
    """Verdict name and the probability that it is right."""
    t1, t2 = p1 > 0.5, p2 > 0.5
    name = {(False, False): 'nominal', (True, False): 'type1', (False, True): 'type2',
            (True, True): 'type1+type2'}[(t1, t2)]
    return name, (p1 if t1 else 1.0 - p1) * (p2 if t2 else 1.0 - p2)


@dataclass
class CrossingVerdict:
    """The verdict of one crossing in one run (one pass of the coach over it)."""
    run_id: str
    crossing_id: str
    crossing_type: str
    direction: str
    stamp_ns: int                     # impact time of the first wheel [ns since epoch]
    speed_mps: float
    latitude_deg: float
    longitude_deg: float
    verdict: str                      # one of VERDICTS
    confidence: float                 # probability that the verdict is right (0 when not assessed)
    p_type1: float
    p_type2: float
    passages: int                     # wheel passages used (assessed)
    wheels: int                       # wheel passages seen
    sawp_band1: float | None          # combined (geometric-mean) normalized SAWP at the impact
    sawp_band2: float | None
    type2_candidate: float | None     # combined highest second band-2 position
    level: int
    message: str
    wheel_messages: list[str] = field(default_factory=list)
    log_mean: tuple[float, float, float] | None = None     # Combined.mean (for the state over runs)
    log_stderr: tuple[float, float, float] | None = None   # Combined.stderr

    def to_json(self) -> dict:
        return asdict(self)


def crossing_verdict(passages: Sequence[Passage], evidence: Sequence[WheelEvidence], config: DetectorConfig,
                     error_severity: float) -> CrossingVerdict:
    """Combine the wheel passages of one crossing pass (module doc)."""
    first = passages[0]
    used = [e for e in evidence if e.assessed]
    msgs = [f'{e.wheel} {e.channel_name}: {e.message}' for e in evidence]
    base: dict[str, Any] = dict(run_id=first.run_id, crossing_id=first.crossing_id,
                                crossing_type=first.crossing_type, direction=first.direction,
                                stamp_ns=int(min(p.stamp_ns for p in passages)),
                                speed_mps=float(np.mean([p.speed_mps for p in passages])),
                                latitude_deg=first.latitude_deg, longitude_deg=first.longitude_deg,
                                wheels=len(evidence), passages=len(used), wheel_messages=msgs)
    if not used:
        return CrossingVerdict(**base, verdict='not_assessed', confidence=0.0, p_type1=math.nan, p_type2=math.nan,
                               sawp_band1=None, sawp_band2=None, type2_candidate=None, level=STALE,
                               message=f'not assessed: no wheel of {len(evidence)} assessed')
    c = combine([e.x for e in used], [e.sigma for e in used])
    p1, p2 = probabilities(c, config)
    name, conf = verdict_of(p1, p2)
    b1, b2, b3 = (math.exp(v) for v in c.mean)
    parts = []
    severity = 0.0
    if p1 > 0.5:
        s = math.sqrt(b1 / config.type1_band1_threshold * b2 / config.type1_band2_threshold)
        severity = max(severity, s)
        parts.append(f'type 1 (P {p1:.2f}, severity {s:.2f})')
    if p2 > 0.5:
        s = b3 / config.type2_band2_threshold
        severity = max(severity, s)
        parts.append(f'type 2 (P {p2:.2f}, severity {s:.2f})')
    level = OK if not parts else (ERROR if severity >= error_severity else WARN)
    text = '; '.join(parts) if parts else f'nominal (P type 1 {p1:.2f}, type 2 {p2:.2f})'
    return CrossingVerdict(**base, verdict=name, confidence=conf, p_type1=p1, p_type2=p2, sawp_band1=b1,
                           sawp_band2=b2, type2_candidate=b3, level=level, log_mean=c.mean, log_stderr=c.stderr,
                           message=f'{text}; confidence {conf:.3f} from {len(used)}/{len(evidence)} wheels')


class CrossingCollector:
    """Groups evaluated wheel passages into crossing passes and gives their verdicts.

    The localizer emits the windows of every instrumented wheel of one crossing pass together, so
    a pass is complete when `wheels` distinct channels of the crossing have arrived, when a
    passage of another crossing (or a channel already in the group) arrives, or on `flush`
    (end of the input; the node calls it after a timeout).
    """

    def __init__(self, calibration: Calibration | None, config: DetectorConfig, error_severity: float,
                 wheels: int = 0) -> None:
        if wheels < 0:
            raise ValueError(f'wheels must be >= 0 (0 = unknown), got {wheels}')
        self.calibration, self.config, self.error_severity, self.wheels = calibration, config, error_severity, wheels
        self._passages: list[Passage] = []
        self._evidence: list[WheelEvidence] = []

    @property
    def pending(self) -> int:
        return len(self._passages)

    def add(self, passage: Passage, evaluation: Evaluation) -> list[CrossingVerdict]:
        """Add one wheel passage; returns the verdicts of the passes this completes (0, 1 or 2)."""
        out = []
        if self._passages:
            head = self._passages[0]
            if ((head.run_id, head.crossing_id) != (passage.run_id, passage.crossing_id)
                    or passage.channel_name in {p.channel_name for p in self._passages}):
                out += self.flush()
        self._passages.append(passage)
        self._evidence.append(wheel_evidence(passage, evaluation, self.calibration, self.config))
        if self.wheels and len(self._passages) >= self.wheels:
            out += self.flush()
        return out

    def flush(self) -> list[CrossingVerdict]:
        if not self._passages:
            return []
        v = crossing_verdict(self._passages, self._evidence, self.config, self.error_severity)
        self._passages, self._evidence = [], []
        return [v]


def verdicts_of(items: Iterable[tuple[Passage, Evaluation]], calibration: Calibration | None,
                config: DetectorConfig, error_severity: float, wheels: int = 0) -> list[CrossingVerdict]:
    """Every crossing verdict of a stream of evaluated passages (batch use)."""
    col = CrossingCollector(calibration, config, error_severity, wheels)
    out = []
    for p, ev in items:
        out += col.add(p, ev)
    return out + col.flush()
