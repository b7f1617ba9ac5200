"""The crossing's own modes (thesis 4.4: hammer test natural frequencies 265, 490, 548, 621 Hz)
as a modal subsystem driven by the contact force at the contact point and seen at the axle box.

Why this form. Thesis 4.4 and 5.3.2 tie the two VABA bands to the crossing's natural response.
Coupled two-way into the reduced model, such modes cannot carry them: the fe-model findings showed
oscillators hung on rail nodes act as absorbers, and a frequency-domain check of this model
(docs/fe-model.md) with the four modes in series between rail and contact, for effective masses
from 150 kg to 5 t, left the contact-force response at 460-650 Hz at most 0.15 of its 230-350 Hz
peak: a rigid 750 kg wheel on a 1.1 GN/m contact spring low-passes everything above the
wheel-track resonance (about 300 Hz here), whatever the crossing does. The axle box of the real
wheelset is not that rigid mass (thesis 5.3.2: the high-frequency response is "relevant to the
local vibration of contact bodies"), so the model adds the crossing's modal response to the
axle-box acceleration as a one-way path: each mode j is driven by the dynamic contact force where
the wheel is on the crossing panel and contributes its accelerance to the ABA,

    eta_j'' + 2 zeta_j Omega_j eta_j' + Omega_j^2 eta_j = win(s) (F - F_static) / m_j,
    ABA_crossing = - sum_j eta_j'' ,

the limit of modes with small participation at the contact (no feedback on F) and large
participation at the axle box. It is discretized with the bilinear transform, which is the
Newmark average-acceleration rule, at the simulation rate. The effective masses m_j were fitted
(docs/fe-model.md) so that the nominal VABA at 28-36 km/h holds its largest global wavelet power in
the thesis's bands (4.3.1) with the thesis's ratio of band 2 to band 1 at the impact (5.4.2).

Trailing direction (thesis 4.3.2): the impact lies on the wing rail, the bands shift slightly
down (240-290, 505-545 Hz) and carry less energy; `trailing_frequency_scale` and
`trailing_participation` express that.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal as ss


@dataclass(frozen=True)
class CrossingModes:
    frequencies_hz: tuple[float, ...] = (265.0, 490.0, 548.0, 621.0)
    modal_masses_kg: tuple[float, ...] = (600.0, 5000.0, 1500.0, 1000.0)
    damping_ratios: tuple[float, ...] = (0.08, 0.04, 0.04, 0.04)
    panel_start_m: float = -1.5       # participation window in facing coordinates (nose tip = 0)
    panel_end_m: float = 2.5
    taper_m: float = 0.6
    trailing_frequency_scale: float = 0.95
    trailing_participation: tuple[float, ...] = (0.9, 0.75, 0.75, 0.75)   # per mode

    def validate(self) -> None:
        n = len(self.frequencies_hz)
        if n == 0 or len(self.modal_masses_kg) != n or len(self.damping_ratios) != n:
            raise ValueError('crossing_modes: frequencies_hz, modal_masses_kg and damping_ratios '
                             'must be non-empty lists of equal length')
        for name in ('frequencies_hz', 'modal_masses_kg'):
            vals = getattr(self, name)
            if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 for v in vals):
                raise ValueError(f'crossing_modes.{name} must hold positive numbers, got {vals!r}')
        if any(not 0 < z < 1 for z in self.damping_ratios):
            raise ValueError(f'crossing_modes.damping_ratios must lie in (0, 1), got {self.damping_ratios!r}')
        if not self.panel_start_m < self.panel_end_m or self.taper_m <= 0:
            raise ValueError('crossing_modes: need panel_start_m < panel_end_m and taper_m > 0')
        if not 0.5 < self.trailing_frequency_scale < 1.5 or len(self.trailing_participation) != n \
                or any(not 0 <= v <= 2 for v in self.trailing_participation):
            raise ValueError('crossing_modes: trailing_frequency_scale in (0.5, 1.5) and one '
                             'trailing_participation in [0, 2] per mode expected')

    def window(self, s_m: np.ndarray) -> np.ndarray:
        """Spatial participation, cosine-tapered, in facing coordinates."""
        s = np.asarray(s_m, dtype=float)
        up = np.clip((s - self.panel_start_m) / self.taper_m, 0, 1)
        down = np.clip((self.panel_end_m - s) / self.taper_m, 0, 1)
        return 0.5 * (1 - np.cos(math.pi * np.minimum(up, down)))

    def axle_box_accel(self, force_dyn_n: np.ndarray, s_m: np.ndarray, fs_hz: float,
                       direction: str) -> np.ndarray:
        """ABA contribution (upward positive) of the crossing modes for a contact-force history."""
        f = np.asarray(self.frequencies_hz, dtype=float)
        part = np.ones(f.size)
        if direction == 'trailing':
            f = f * self.trailing_frequency_scale
            part = np.asarray(self.trailing_participation, dtype=float)
        drive = self.window(s_m) * np.asarray(force_dyn_n, dtype=float)
        out = np.zeros_like(drive)
        for fj, mj, zj, pj in zip(f, self.modal_masses_kg, self.damping_ratios, part):
            wj = 2 * math.pi * fj
            # modal accelerance (s^2 / m) / (s^2 + 2 zeta Omega s + Omega^2), bilinear = Newmark
            b, a = ss.bilinear([1.0 / mj, 0.0, 0.0], [1.0, 2 * zj * wj, wj ** 2], fs=fs_hz)
            out -= pj * ss.lfilter(b, a, drive)
        return out
