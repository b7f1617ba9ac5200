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
axle-box acceleration as a one-way path: each mode j is driven by the contact forces where the
wheel is on the crossing panel and contributes its accelerance to the ABA,

    eta_j'' + 2 zeta_j Omega_j eta_j' + Omega_j^2 eta_j = win(s) phi_j(s) (F_N + r_j F_W) / m_j,
    ABA_crossing = - sum_j eta_j'' ,

the limit of modes with small participation at the contact (no feedback on F) and large
participation at the axle box. It is discretized with the bilinear transform, which is the
Newmark average-acceleration rule, at the simulation rate.

Where the wheel lands (thesis 4.3.2, 4.4). The contact force acts on two bodies: the wing rail
and the nose. A mode's participation at the contact point is its shape there, which differs
between them (thesis Figures 4.14-4.15: the nose, where the hammer test was taken, vibrates
with larger amplitude at the higher modes; the two wing rails do not even move in phase with
each other: bending and torsion), so each mode j has its effective mass m_j seen from the nose
and the ratio r_j of its shape at the wing-rail contact to that at the nose (signed), and is
driven by the total forces F_N on the nose and F_W on the wing rail, static load included: a
quasi-static moving load only shifts eta_j slowly, but the load moving from one body to the other
over the two-point zone (1-3 ms) is a step of F_static (1 - r_j) / m_j in the modal force.
Facing, the wheel lands on the nose: that step and the impact force on the nose act the same way.
Trailing, it leaves the nose for the wing rail: the step is reversed and the impact acts through
the wing rail's participation (r_j below 1 for the band-1 mode), so the two partly cancel. The
step also sharpens with speed, more at band 2 than at band 1. This is the physics behind the
thesis's weaker trailing response; nothing in this module knows the running direction. The
effective masses, shape ratios and damping are fitted (docs/fe-model.md: to the thesis's facing
and trailing bands, their growth with speed, the facing/trailing ratio and the degradation
states); the frequencies are the hammer test's.

The shape along the crossing (thesis 4.4, Figures 4.14-4.15). The hammer test's operational
deflection shapes are bending waves along the crossing rails, longer at the lower frequencies. Each
mode's participation therefore varies with the contact's place s (from the nose tip, facing
coordinates) as a standing bending wave with the wavenumber a beam of the crossing rails' section
has at the mode's frequency (Euler-Bernoulli: k_j^4 = Omega_j^2 mu / EI; UIC54: wavelengths 2.66,
1.96, 1.85 and 1.74 m),

    phi_j(s) = sin(k_j (s - s0_j)) / sin(k_j (s_ref - s0_j)),

1 at the nominal landing s_ref (where m_j and r_j are the mode's effective mass and shape ratio)
and zero at its node s0_j. The nodes are fitted (docs/fe-model.md): the 265, 490 and 621 Hz modes
have their antinode at the landing (nearly uniform over the 0.2-0.4 m where the wheel lands and
the type-2 irregularity lies), the 548 Hz mode its node 0.06 m past the nose tip, so its
participation grows along the nose (1.15x at the type-1 landing, 0.286 m; 1.45x at the
irregularity, 0.37 m).
The slowly moving static load changes phi_j at V k_j / 2 pi, a few hertz: no response in the bands.

One band-2 position (thesis 5.3.3). Two band-2 modes of similar amplitude beat at their difference
frequency (490 and 621 Hz: 7.6 ms), and a lightly damped 490 Hz mode rings long enough for the
beat to make a second SAWP[460,650] hump 6-7 ms after the impact: a nominal passage would carry
a second band-2 position that the thesis's nominal passages do not show (its type-2 rule, a second
position >= 0.3 x gamma, applies to both directions). The fit therefore also requires every
nominal passage at 20-45 km/h, facing and trailing, to show one band-2 position only
(benchmarks/validation_table.py checks it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal as ss


@dataclass(frozen=True)
class CrossingModes:
    frequencies_hz: tuple[float, ...] = (265.0, 490.0, 548.0, 621.0)
    # fitted (docs/fe-model.md); the frequencies are the hammer test's (thesis 4.4)
    modal_masses_kg: tuple[float, ...] = (625.0, 4160.0, 1400.0, 3560.0)    # seen from the nose
    wing_shape_ratio: tuple[float, ...] = (0.828, 1.17, 0.414, 2.0)   # shape at wing rail / at nose
    damping_ratios: tuple[float, ...] = (0.0784, 0.0188, 0.038, 0.209)
    # bending shape along the crossing (fitted nodes, docs/fe-model.md; section: UIC54, thesis 2.2.1)
    shape_node_m: tuple[float, ...] = (-0.416, -0.24, 0.06, -0.185)
    shape_reference_m: float = 0.25   # the nominal landing: phi_j = 1 there
    section_bending_stiffness_n_m2: float = 4909800.0    # E I: 210 GPa x 2338 cm^4
    section_mass_kg_per_m: float = 54.77
    panel_start_m: float = -1.5       # participation window in facing coordinates (nose tip = 0)
    panel_end_m: float = 2.5
    taper_m: float = 0.6

    def validate(self) -> None:
        n = len(self.frequencies_hz)
        if n == 0 or any(len(getattr(self, k)) != n for k in
                         ('modal_masses_kg', 'wing_shape_ratio', 'damping_ratios', 'shape_node_m')):
            raise ValueError('crossing_modes: frequencies_hz, modal_masses_kg, wing_shape_ratio, '
                             'damping_ratios and shape_node_m must be non-empty lists of equal length')
        if any(not -2.0 <= r <= 2.0 for r in self.wing_shape_ratio):
            raise ValueError(f'crossing_modes.wing_shape_ratio must lie in [-2, 2], got {self.wing_shape_ratio!r}')
        for name in ('frequencies_hz', 'modal_masses_kg'):
            vals = getattr(self, name)
            if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 for v in vals):
                raise ValueError(f'crossing_modes.{name} must hold positive numbers, got {vals!r}')
        if any(not 0 < z < 1 for z in self.damping_ratios):
            raise ValueError(f'crossing_modes.damping_ratios must lie in (0, 1), got {self.damping_ratios!r}')
        if not self.panel_start_m < self.panel_end_m or self.taper_m <= 0:
            raise ValueError('crossing_modes: need panel_start_m < panel_end_m and taper_m > 0')
        if not (self.section_bending_stiffness_n_m2 > 0 and self.section_mass_kg_per_m > 0):
            raise ValueError('crossing_modes: section_bending_stiffness_n_m2 and section_mass_kg_per_m '
                             'must be positive')
        at_ref = np.sin(self.wavenumbers_per_m() * (self.shape_reference_m - np.asarray(self.shape_node_m)))
        if np.any(np.abs(at_ref) < 0.2):
            raise ValueError(f'crossing_modes.shape_node_m {self.shape_node_m!r}: a node lies within '
                             f'{math.asin(0.2) / (2 * math.pi):.2f} wavelength of shape_reference_m '
                             f'({self.shape_reference_m} m), where each mode\'s mass is defined')

    def wavenumbers_per_m(self) -> np.ndarray:
        """Bending wavenumber of the crossing rails' section at each mode's frequency (Euler-Bernoulli)."""
        omega = 2 * math.pi * np.asarray(self.frequencies_hz, dtype=float)
        return (omega ** 2 * self.section_mass_kg_per_m / self.section_bending_stiffness_n_m2) ** 0.25

    def shapes(self, s_m: np.ndarray) -> np.ndarray:
        """phi_j(s) per mode (rows), 1 at shape_reference_m, 0 at the mode's node."""
        k = self.wavenumbers_per_m()[:, None]
        s0 = np.asarray(self.shape_node_m, dtype=float)[:, None]
        s = np.asarray(s_m, dtype=float)[None, :]
        return np.sin(k * (s - s0)) / np.sin(k * (self.shape_reference_m - s0))

    def window(self, s_m: np.ndarray) -> np.ndarray:
        """Spatial participation, cosine-tapered, in facing coordinates."""
        s = np.asarray(s_m, dtype=float)
        up = np.clip((s - self.panel_start_m) / self.taper_m, 0, 1)
        down = np.clip((self.panel_end_m - s) / self.taper_m, 0, 1)
        return 0.5 * (1 - np.cos(math.pi * np.minimum(up, down)))

    def axle_box_accel(self, wing_force_n: np.ndarray, nose_force_n: np.ndarray, s_m: np.ndarray,
                       fs_hz: float) -> np.ndarray:
        """ABA contribution (upward positive) of the crossing modes for the contact-force histories
        on the wing rail and on the nose (total forces; the filters start in equilibrium with the
        first sample)."""
        win = self.window(s_m)
        fw = win * np.asarray(wing_force_n, dtype=float)
        fn = win * np.asarray(nose_force_n, dtype=float)
        out = np.zeros_like(fw)
        for fj, mj, rj, zj, phi in zip(self.frequencies_hz, self.modal_masses_kg,
                                       self.wing_shape_ratio, self.damping_ratios, self.shapes(s_m)):
            wj = 2 * math.pi * fj
            drive = phi * (fn + rj * fw) / mj
            # modal accelerance s^2 / (s^2 + 2 zeta Omega s + Omega^2), bilinear = Newmark
            b, a = ss.bilinear([1.0, 0.0, 0.0], [1.0, 2 * zj * wj, wj ** 2], fs=fs_hz)
            y, _ = ss.lfilter(b, a, drive, zi=ss.lfilter_zi(b, a) * drive[0])
            out -= y
        return out
