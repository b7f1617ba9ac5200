"""Rail welds: where they lie on the route and the ABA transient a wheel makes on one.

Thesis 5.2.1 (Figure 5.5): welds and other discontinuities (insulated joints, poorly
qualified welds) make ABA transients whose amplitude and duration differ only little from a
crossing's, so they cannot be told apart in the time domain; their wavelet power, though, sits
in other bands and differs from weld to weld (weld 1 strong in 200-400 Hz, weld 2 in
500-700 Hz). Figure 5.5 shows two welds beside the crossing, which is how crossing panels are
joined to the plain track.

Model: each weld is a short geometric irregularity exciting the wheel-track system, its ABA a
sum of damped modes a(t) = A * sum_m w_m exp(-zeta_m 2 pi f_m t) sin(2 pi f_m t) with
one mode per configured band (`WeldSpec.bands_hz`, by default the P2 region 60-150 Hz and the
pinned-pinned region 700-1100 Hz of plain track, i.e. outside the crossing bands 230-350 and
460-650 Hz of thesis 5.3.3), random weights and signs per weld, and the peak A growing linearly with speed
(a dip of fixed depth and length gives an impact velocity proportional to V). Deterministic for
a seed.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .scenario import WeldSpec

#: length of a weld transient [s]; the slowest default mode (60 Hz, zeta 0.08) decays by e^-4 in it
RESPONSE_S = 0.13
#: modal damping ratios are drawn from this range
ZETA_RANGE = (0.06, 0.15)
#: log-normal sigma of the weld-to-weld amplitude ("poorly qualified" welds are larger)
SEVERITY_SIGMA = 0.35


@dataclass(frozen=True)
class Weld:
    s_m: float            # along the route from its first point [m]
    rail: str             # 'left' | 'right', looking towards increasing route distance
    severity: float       # amplitude factor of this weld [-]
    seed: int             # seeds the weld's modal weights, frequencies and signs
    beside: str = ''      # id of the crossing it joins, '' for plain track


def plan_welds(spec: WeldSpec, lo_m: float, hi_m: float,
               noses: Sequence[tuple[str, float, str]], seed: int) -> tuple[Weld, ...]:
    """Welds on both rails between `lo_m` and `hi_m`: every `spacing_m` (+- `jitter_m`), the two
    rails staggered by half a spacing, none within `clear_of_crossings_m` of a nose tip, plus
    the welds beside each crossing on its nose rail. `noses` = (crossing id, s_m, nose rail)."""
    rng = np.random.default_rng([seed, 0x57E1D])
    welds: list[Weld] = []
    nose_s = np.array([s for _, s, _ in noses], dtype=float)
    if spec.spacing_m > 0:
        for k, rail in enumerate(('left', 'right')):
            base = np.arange(lo_m + spec.spacing_m * (0.5 + 0.5 * k), hi_m, spec.spacing_m)
            pos = base + rng.uniform(-spec.jitter_m, spec.jitter_m, base.size)
            for s in pos:
                if nose_s.size and np.min(np.abs(nose_s - s)) < spec.clear_of_crossings_m:
                    continue
                welds.append(Weld(float(s), rail, float(rng.lognormal(0.0, SEVERITY_SIGMA)),
                                  int(rng.integers(1 << 31))))
    for cid, s_nose, rail in noses:
        for off in spec.beside_crossings_m:
            welds.append(Weld(float(s_nose + off), rail, float(rng.lognormal(0.0, SEVERITY_SIGMA)),
                              int(rng.integers(1 << 31)), beside=cid))
    welds = [w for w in welds if lo_m <= w.s_m <= hi_m]
    welds.sort(key=lambda w: w.s_m)
    return tuple(welds)


def weld_response(weld: Weld, spec: WeldSpec, speed_mps: float, fs_hz: float) -> np.ndarray:
    """ABA transient of one wheel running over `weld` at `speed_mps`, float32 [m/s^2];
    sample 0 is the wheel at the weld."""
    rng = np.random.default_rng(weld.seed)
    t = np.arange(int(round(RESPONSE_S * fs_hz))) / fs_hz
    weights = rng.dirichlet(np.full(len(spec.bands_hz), 0.8))
    out = np.zeros_like(t)
    for (lo, hi), w in zip(spec.bands_hz, weights):
        f = rng.uniform(lo, hi)
        zeta = rng.uniform(*ZETA_RANGE)
        out += w * rng.choice((-1.0, 1.0)) * np.exp(-zeta * 2 * np.pi * f * t) * np.sin(2 * np.pi * f * t)
    out *= 0.5 * (1 + np.cos(np.pi * t / t[-1]))        # fade to exactly 0 at the end
    peak = np.max(np.abs(out))
    amplitude = spec.amplitude_mps2 * weld.severity * speed_mps / spec.ref_speed_mps
    return (out * (amplitude / peak if peak > 0 else 0.0)).astype(np.float32)
