"""Synthetic passage windows for the detector-node, calibration and report tests and the benchmark.

A crossing impact excites the two characteristic bands of thesis 5.3.2 (230-350 and 460-650 Hz):
modelled as damped 280 Hz and 550 Hz bursts at the impact plus white noise. Type 1 (uneven
deformation) raises both bursts at the impact; type 2 (local nose irregularity) adds a second
550 Hz burst further along the nose (thesis 5.3.3, Figure 5.10). Amplitudes grow with speed
(thesis 4.3.1), so SAWP grows with speed squared.
"""
from __future__ import annotations

import numpy as np

from crossing_detector.passage import Passage

FS_HZ = 25_600.0
WINDOW_S = 0.4
IMPACT_S = 0.1
TYPE2_DELAY_S = 0.03

#: (280 Hz amplitude, 550 Hz amplitude, second 550 Hz burst) per kind, at 30 m/s [m/s^2];
#: 'degraded' and 'repaired' follow thesis 5.4.2 (repair lowered band 2 at A and B, not band 1).
#: The detector reads both bands at the SAWP[230,350] crest, 1.8 ms after the bursts' peak here
#: (`assess.sawp_crest`), where band 1 is 1/0.895 of its value at that peak: the 550 Hz
#: amplitudes are sqrt(1/0.895) of what they were when it was read at the peak.
KINDS = {'nominal': (60.0, 31.7, 0.0), 'type1': (95.0, 79.3, 0.0), 'type2': (60.0, 31.7, 47.6),
         'degraded': (95.0, 79.3, 63.4), 'repaired': (95.0, 65.5, 58.1)}


def _burst(t_s: np.ndarray, t0_s: float, f_hz: float, amp: float, tau_s: float) -> np.ndarray:
    """Sine at f_hz peaking at t0_s: fast rise (tau/4), exponential decay (tau)."""
    dt = t_s - t0_s
    envelope = np.exp(-np.abs(dt) / np.where(dt >= 0, tau_s, tau_s / 4))
    return amp * envelope * np.sin(2 * np.pi * f_hz * dt)


def synthetic_aba(kind: str, speed_mps: float, seed: int = 0) -> tuple[np.ndarray, int]:
    """(ABA window [m/s^2], impact index) for `kind` in KINDS."""
    a280, a550, a550_b = (a * speed_mps / 30.0 for a in KINDS[kind])
    t = np.arange(int(WINDOW_S * FS_HZ)) / FS_HZ
    x = (_burst(t, IMPACT_S, 280.0, a280, 0.012) + _burst(t, IMPACT_S, 550.0, a550, 0.006)
         + _burst(t, IMPACT_S + TYPE2_DELAY_S, 550.0, a550_b, 0.006))
    x += np.random.default_rng(seed).normal(0.0, 1.0, t.size)
    return x.astype(np.float32), int(IMPACT_S * FS_HZ)


def synthetic_passage(kind: str, crossing_id: str = 'X1', crossing_type: str = '54E1-1:9',
                      speed_mps: float = 30.0, seed: int = 0, direction: str = 'facing',
                      wheel: str = 'leading', run_id: str = 'run-1', stamp_ns: int = 1_700_000_000_000_000_000,
                      complete: bool = True, flags: list[str] | None = None,
                      channel_name: str = 'a1_left_z', latitude_deg: float = float('nan'),
                      longitude_deg: float = float('nan'), impact_where_expected: bool = True) -> Passage:
    aba, impact = synthetic_aba(kind, speed_mps, seed)
    distance_m = ((np.arange(aba.size) - impact) / FS_HZ * speed_mps + 0.3).astype(np.float32)
    return Passage(crossing_id=crossing_id, crossing_type=crossing_type, direction=direction, wheel=wheel,
                   channel_name=channel_name, speed_mps=speed_mps, sample_rate_hz=FS_HZ, aba=aba,
                   distance_m=distance_m, impact_index=impact, stamp_ns=stamp_ns, run_id=run_id,
                   impact_distance_m=0.3, position_sigma_m=0.2, latitude_deg=latitude_deg, longitude_deg=longitude_deg,
                   impact_where_expected=impact_where_expected, complete=complete, flags=list(flags or []))


def nominal_calibration(speeds_mps=(20.0, 30.0, 40.0)):
    """A calibration fitted on nominal synthetic passages (facing, leading) at `speeds_mps`."""
    from crossing_detector.assess import DEFAULT_CONFIG, nominal_gamma
    from crossing_detector.calibration import Calibration, ReferenceSample
    samples = []
    for i, v in enumerate(speeds_mps):
        p = synthetic_passage('nominal', speed_mps=v, seed=i)
        samples.append(ReferenceSample(p.crossing_type, p.direction, p.wheel, v,
                                       nominal_gamma(p.aba, p.sample_rate_hz, DEFAULT_CONFIG, p.impact_index)))
    return Calibration.fit(samples, DEFAULT_CONFIG)
