"""Time integration of the wheel passing the crossing on the reduced track (thesis 2.2, 3.3.2).

Degrees of freedom (all vertical, downward positive):
  wheel:  unsprung mass m_u under the primary suspension (k_p, c_p) carrying the sprung share m_s,
          with (m_u + m_s) g = the static wheel load (84.3 kN, thesis 2.4.1);
  track:  the modal coordinates of `track.TrackModes` (mass-normalised, modal damping);
  crossing: the modal crossing subsystem of `crossing_modes`, driven by the contact forces on the
          wing rail and on the nose and seen at the axle box (one-way coupling, see that module).
Contact: penetration delta = z_u - w_contact + h(s), F = C_H(s) max(delta, 0)^1.5 (loss of
contact), where h = max(h_W, h_N) is the rigid wheel's trajectory over the wing rail W and the
nose N (`geometry.wheel_trajectories`): the load is on the body the wheel rolls on, the wing rail
before the transfer and the nose after it when facing, the other way round trailing (thesis
4.3.2). The load moves from one body to the other over the two-point zone where the two
trajectories are within `TWO_POINT_M` of each other (thesis 2.4.2: two contact patches 8 mm
apart at t3), and C_H with it from one body's Hertz constant to the other's, so neither jumps.

Integration: Newmark average acceleration (beta = 1/4, gamma = 1/2: unconditionally stable, no
numerical damping) at a multiple of 25.6 kHz. Every linear DOF is uncoupled except the 2x2 wheel
block, so the constant effective stiffness is inverted once; each step the free (F = 0)
prediction is formed and the contact is condensed to one scalar equation in delta, solved by
Newton (`contact.solve_penetration`). The wheel starts in static equilibrium a lead-in distance
before the output window, which is discarded.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .contact import solve_penetration
from .crossing_modes import CrossingModes
from .track import TrackModes

GRAVITY_MPS2 = 9.81
CHUNK = 4096
NO_BODY_M = -1.0        # trajectory height standing for "this body is not under the wheel"
#: half-width of the two-point zone in trajectory height: about the static Hertz approach (0.1 mm),
#: i.e. about 20 mm of travel at the nominal 10 mrad dip (thesis 2.4.2: contacts 8 mm apart at t3)
TWO_POINT_M = 1.0e-4


@dataclass(frozen=True)
class VehicleParams:
    unsprung_mass_kg: float = 750.0
    static_load_n: float = 84.3e3
    primary_stiffness_n_per_m: float = 1150e3
    primary_damping_ns_per_m: float = 2500.0

    def validate(self) -> None:
        for name, v in self.__dict__.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 or not math.isfinite(v):
                raise ValueError(f'vehicle parameter {name} must be a positive number, got {v!r}')
        if self.static_load_n <= self.unsprung_mass_kg * GRAVITY_MPS2:
            raise ValueError('vehicle.static_load_n must exceed the unsprung weight')

    @property
    def sprung_mass_kg(self) -> float:
        return self.static_load_n / GRAVITY_MPS2 - self.unsprung_mass_kg


@dataclass
class SimResult:
    fs_hz: float
    running_m: np.ndarray         # wheel position in the running direction from the nose tip
    contact_force_n: np.ndarray   # normal contact force
    nose_force_n: np.ndarray      # the part of it on the nose (the rest is on the wing rail)
    wheel_accel_mps2: np.ndarray  # vertical axle-box acceleration, upward positive
    crossing_part_mps2: np.ndarray  # the part of it carried by the crossing modes


#: nose tip position relative to the middle of the modelled track [m]; the value the crossing modes
#: were fitted with (docs/fe-model.md), which centred the default 2 m + 1.2 m lead-in / 2 m window
NOSE_TIP_FROM_TRACK_MIDDLE_M = 0.6


def simulate(track: TrackModes, vehicle: VehicleParams, crossing: CrossingModes,
             c_wing: float, c_nose: float, trajectory_s_m: np.ndarray,
             wing_h_m: np.ndarray, nose_h_m: np.ndarray, speed_mps: float, direction: str, start_m: float, end_m: float,
             lead_in_m: float, fs_hz: float) -> SimResult:
    """Wheel running from start_m - lead_in_m to end_m (running coordinate, nose tip = 0)."""
    tp = track.params
    dt = 1.0 / fs_hz
    # samples on a grid anchored at the nose tip (p = 0 is a sample), so windows that overlap
    # share their sample positions
    step_m = speed_mps * dt
    n_before = int(math.ceil(-start_m / step_m - 1e-9))
    n_out = n_before + int(math.floor(end_m / step_m + 1e-9)) + 1
    n_lead = int(math.ceil(lead_in_m / step_m))
    n = n_out + n_lead
    p = (np.arange(n) - n_lead - n_before) * step_m
    # the nose tip sits at a fixed place on the track (relative to the sleepers), whatever window is
    # asked for: the response must not depend on where the caller starts and ends the window
    x0 = 0.5 * tp.length_m + NOSE_TIP_FROM_TRACK_MIDDLE_M
    x = x0 + p
    lo_x, hi_x = tp.end_zone_m + tp.sleeper_spacing_m, tp.length_m - tp.end_zone_m - tp.sleeper_spacing_m
    if x[0] < lo_x or x[-1] > hi_x:
        raise ValueError(f'passage from {p[0]:.1f} m to {p[-1]:.1f} m around the nose tip does not fit the '
                         f'{tp.length_m:.1f} m track (usable {lo_x - x0:.1f} to {hi_x - x0:.1f} m): '
                         f'shorten before_m/after_m or add track.n_bays')
    s = p if direction == 'facing' else -p
    hw = np.interp(s, trajectory_s_m, np.maximum(wing_h_m, NO_BODY_M))
    hn = np.interp(s, trajectory_s_m, np.maximum(nose_h_m, NO_BODY_M))
    h = np.maximum(hw, hn)
    blend = np.clip((hn - hw) / (2 * TWO_POINT_M) + 0.5, 0.0, 1.0)
    on_nose = blend * blend * (3.0 - 2.0 * blend)        # share of the load on the nose
    c_h = c_wing + (c_nose - c_wing) * on_nose

    # linear DOFs: the track modes (unit modal mass). Newmark average acceleration on a linear
    # mode is the trapezoidal rule, i.e. the bilinear transform of 1/(s^2 + 2 zeta w s + w^2):
    #   y[n+1] = (q[n+1] + 2 q[n] + q[n-1]) / d0 - c1 y[n] - c2 y[n-1],   q = modal force,
    # the same numbers with fewer operations per step (no velocity/acceleration states needed)
    omega, zeta = track.omega_rad_s, track.damping_ratio
    kb = 2.0 / dt
    a0, a2 = kb ** 2, 2.0 * kb                       # Newmark constants 4/dt^2, 4/dt (wheel)
    a1 = kb
    d0 = kb ** 2 + 2 * zeta * omega * kb + omega ** 2
    inv_k = 1.0 / d0
    c1 = (2 * omega ** 2 - 2 * kb ** 2) * inv_k
    c2 = (kb ** 2 - 2 * zeta * omega * kb + omega ** 2) * inv_k

    # wheel block
    mu, ms = vehicle.unsprung_mass_kg, vehicle.sprung_mass_kg
    kp, cp = vehicle.primary_stiffness_n_per_m, vehicle.primary_damping_ns_per_m
    mw = np.diag([mu, ms])
    kw = kp * np.array([[1.0, -1.0], [-1.0, 1.0]])
    cw = cp * np.array([[1.0, -1.0], [-1.0, 1.0]])
    iw = np.linalg.inv(kw + a0 * mw + a1 * cw)
    i00, i01, i10, i11 = iw[0, 0], iw[0, 1], iw[1, 0], iw[1, 1]
    g_u, g_s = mu * GRAVITY_MPS2, ms * GRAVITY_MPS2
    # Newmark right-hand side of the wheel block, M (a0 u + a2 v + a) + C (a1 u + v) + f, expanded
    ru_zu, ru_zs, ru_vu, ru_vs = a0 * mu + a1 * cp, -a1 * cp, a2 * mu + cp, -cp
    rs_zs, rs_zu, rs_vs, rs_vu = a0 * ms + a1 * cp, -a1 * cp, a2 * ms + cp, -cp
    c_res = track.residual_compliance_m_per_n

    def gvec(lo: int, hi: int) -> np.ndarray:
        return track.mode_shapes_at(x[lo:hi])

    # static equilibrium at the first position
    f0 = vehicle.static_load_n
    g_first = gvec(0, 1)[0]
    q = g_first * f0                   # modal force at step n
    q_prev = q.copy()                  # ... and n-1
    y = q / omega ** 2
    y_prev = y.copy()
    delta = (f0 / c_h[0]) ** (2.0 / 3.0)
    zu = g_first @ y + c_res * f0 - h[0] + delta
    zs = zu + g_s / kp
    vu = vs = au_w = as_w = 0.0

    force = np.empty(n)
    accel = np.empty(n)
    force[0], accel[0] = f0, 0.0
    for lo in range(1, n, CHUNK):
        hi = min(lo + CHUNK, n)
        g_chunk = gvec(lo, hi)
        gi_chunk = g_chunk * inv_k
        sg_chunk = np.einsum('ij,ij->i', g_chunk, gi_chunk) + c_res + i00
        for i in range(hi - lo):
            k = lo + i
            g = g_chunk[i]
            y_hat = (2.0 * q + q_prev) * inv_k - c1 * y - c2 * y_prev
            # wheel prediction without contact force
            r0 = ru_zu * zu + ru_zs * zs + ru_vu * vu + ru_vs * vs + mu * au_w + g_u
            r1 = rs_zs * zs + rs_zu * zu + rs_vs * vs + rs_vu * vu + ms * as_w + g_s
            zu_hat = i00 * r0 + i01 * r1
            zs_hat = i10 * r0 + i11 * r1
            ck = c_h[k]
            delta = solve_penetration(zu_hat - g @ y_hat + h[k], sg_chunk[i], ck, delta)
            f = ck * delta * math.sqrt(delta)
            y_prev, y = y, y_hat + f * gi_chunk[i]
            q_prev, q = q, f * g
            zu_new = zu_hat - f * i00
            zs_new = zs_hat - f * i10
            au_new = a0 * (zu_new - zu) - a2 * vu - au_w
            as_new = a0 * (zs_new - zs) - a2 * vs - as_w
            vu += 0.5 * dt * (au_w + au_new)
            vs += 0.5 * dt * (as_w + as_new)
            zu, zs, au_w, as_w = zu_new, zs_new, au_new, as_new
            force[k] = f
            accel[k] = -au_new
    nose = force * on_nose
    crossing_aba = crossing.axle_box_accel(force - nose, nose, s, fs_hz)
    return SimResult(fs_hz, p[n_lead:], force[n_lead:], nose[n_lead:],
                     accel[n_lead:] + crossing_aba[n_lead:], crossing_aba[n_lead:])

