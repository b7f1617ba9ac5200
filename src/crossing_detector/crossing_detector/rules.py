"""Detection rules of thesis 5.3.3 on the normalized SAWP curves (eq. 5.3), with severities.

Type 1 (uneven deformation between wing rail and nose, thesis 5.3.2-5.3.3): at the impact
SAWP[230,350] >= 1 and SAWP[460,650] >= 0.6. Severity "increases with both values": we report the
geometric mean of the two threshold ratios, sqrt((b1/T1) (b2/T2)), which is >= 1 when detected.

Type 2 (local irregularity of the crossing nose, thesis 5.3.3, 5.4.2): more than one distinct
position with SAWP[460,650] >= 0.3. A position is a peak of the curve at or above the threshold;
two peaks are distinct when they are at least `min_separation_samples` apart and each stands out
of the valley between them by `min_prominence_ratio` of its height (a ripple on one hump is not a
second position). The peak closest to the impact is the intrinsic one (arrow A of Fig. 5.10/5.12);
the others are the locations of the irregularity (arrow B). Severity "increases with
SAWP[460,650]": the highest extra peak divided by the threshold (>= 1 when detected).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks


@dataclass(frozen=True)
class Verdict:
    detected: bool
    severity: float


def type1(b1_at_impact: float, b2_at_impact: float, t1: float, t2: float) -> Verdict:
    """Step 1 of thesis 5.3.3."""
    detected = b1_at_impact >= t1 and b2_at_impact >= t2
    severity = math.sqrt((b1_at_impact / t1) * (b2_at_impact / t2)) if detected else 0.0
    return Verdict(bool(detected), float(severity))


def distinct_peaks(curve: np.ndarray, threshold: float, min_separation_samples: int,
                   min_prominence_ratio: float) -> np.ndarray:
    """Indices of the distinct positions of `curve` at or above `threshold` (ascending)."""
    peaks, props = find_peaks(curve, height=threshold, distance=max(int(min_separation_samples), 1),
                              prominence=0.0)
    keep = props['prominences'] >= min_prominence_ratio * props['peak_heights']
    return peaks[keep]


def type2(b2_curve: np.ndarray, impact_index: int, threshold: float, min_separation_samples: int,
          min_prominence_ratio: float) -> tuple[Verdict, list[int]]:
    """Step 2 of thesis 5.3.3: (verdict, sample indices of the extra peaks)."""
    peaks = distinct_peaks(b2_curve, threshold, min_separation_samples, min_prominence_ratio)
    if peaks.size <= 1:
        return Verdict(False, 0.0), []
    intrinsic = peaks[np.argmin(np.abs(peaks - impact_index))]
    extra = peaks[peaks != intrinsic]
    severity = float(b2_curve[extra].max() / threshold)
    return Verdict(True, severity), [int(i) for i in extra]


def type2_candidate(b2_curve: np.ndarray, impact_index: int, min_separation_samples: int,
                    min_prominence_ratio: float) -> float:
    """Height of the highest distinct band-2 position other than the intrinsic one (the arrow-B
    candidate of thesis 5.3.3), with no threshold: 0 when the curve has no second position. The
    type-2 rule is this value >= its threshold; the crossing verdict's confidence uses the margin."""
    peaks = distinct_peaks(b2_curve, 0.0, min_separation_samples, min_prominence_ratio)
    if peaks.size <= 1:
        return 0.0
    intrinsic = peaks[np.argmin(np.abs(peaks - impact_index))]
    return float(b2_curve[peaks[peaks != intrinsic]].max())
