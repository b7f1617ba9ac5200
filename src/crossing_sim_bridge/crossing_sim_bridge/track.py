"""Vertical half-track: Timoshenko rail elements on discrete railpad / sleeper / ballast supports,
reduced to its undamped modes (thesis 2.2.1 and 3.3.2 give the support values).

The rail is meshed with two-node Timoshenko elements (Friedman and Kosmatka 1993: exact static
shape functions, no shear locking), each rail seat carries a railpad spring-damper to a sleeper
mass, and each sleeper stands on a ballast spring-damper to ground. The ballast stiffness and
damping quoted per sleeper (90 MN/m, 64 kNs/m, thesis 2.2.1) are split equally between the two
rail seats, because this model carries one rail of the half-track.

The assembled system is reduced to its mass-normalised modes below `max_mode_hz`, with modal
damping taken from the diagonal of the projected damping matrix, plus a constant residual
(static) compliance of the truncated modes at the contact point. The wheel then sees the rail
through `mode_shapes_at(x)`, a C2 cubic spline through the nodal deflections, which removes the
mesh-passing line V / L_e the fe-model findings warned about (75 mm elements at 21 m/s: 280 Hz).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.interpolate import CubicSpline


@dataclass(frozen=True)
class TrackParams:
    """Rail, support and mesh parameters (SI units)."""
    young_pa: float = 210e9
    shear_modulus_pa: float = 81e9
    area_m2: float = 69.77e-4
    inertia_m4: float = 2338e-8
    mass_kg_per_m: float = 54.77
    shear_coefficient: float = 0.4
    sleeper_spacing_m: float = 0.6
    pad_stiffness_n_per_m: float = 1560e6
    pad_damping_ns_per_m: float = 67.5e3
    sleeper_mass_kg: float = 150.0
    ballast_stiffness_n_per_m: float = 45e6      # 90 MN/m per sleeper, half per rail seat
    ballast_damping_ns_per_m: float = 32e3       # 64 kNs/m per sleeper, half per rail seat
    element_length_m: float = 0.025
    n_bays: int = 50                             # track length = n_bays * sleeper spacing
    end_zone_m: float = 3.0                      # absorbing end zones: extra rail damping
    end_damping_ns_per_m2: float = 4e5           # dashpot to ground per metre of rail, end zones
    max_mode_hz: float = 5000.0

    def validate(self) -> None:
        for name, value in self.__dict__.items():
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
                raise ValueError(f'track parameter {name} must be a finite number, got {value!r}')
            if value < 0 or (value == 0 and name not in ('end_damping_ns_per_m2', 'end_zone_m')):
                raise ValueError(f'track parameter {name} must be positive, got {value!r}')
        per_bay = self.sleeper_spacing_m / self.element_length_m
        if abs(per_bay - round(per_bay)) > 1e-6:
            raise ValueError('track.element_length_m must divide track.sleeper_spacing_m '
                             f'({self.sleeper_spacing_m} / {self.element_length_m} = {per_bay:.4f})')

    @property
    def length_m(self) -> float:
        return self.n_bays * self.sleeper_spacing_m

    @property
    def shear_parameter(self) -> float:
        """Phi = 12 EI / (kappa G A L^2) of one element."""
        return 12.0 * self.young_pa * self.inertia_m4 / (
            self.shear_coefficient * self.shear_modulus_pa * self.area_m2 * self.element_length_m ** 2)


def timoshenko_element(p: TrackParams) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass (translational + rotary) of one element, DOFs (w1, t1, w2, t2)."""
    L, phi = p.element_length_m, p.shear_parameter
    ei = p.young_pa * p.inertia_m4
    k = ei / ((1 + phi) * L ** 3) * np.array([
        [12, 6 * L, -12, 6 * L],
        [6 * L, (4 + phi) * L ** 2, -6 * L, (2 - phi) * L ** 2],
        [-12, -6 * L, 12, -6 * L],
        [6 * L, (2 - phi) * L ** 2, -6 * L, (4 + phi) * L ** 2]])
    c = p.mass_kg_per_m * L / (210 * (1 + phi) ** 2)
    m11 = 70 * phi ** 2 + 147 * phi + 78
    m12 = (35 * phi ** 2 + 77 * phi + 44) * L / 4
    m13 = 35 * phi ** 2 + 63 * phi + 27
    m14 = -(35 * phi ** 2 + 63 * phi + 26) * L / 4
    m22 = (7 * phi ** 2 + 14 * phi + 8) * L ** 2 / 4
    m24 = -(7 * phi ** 2 + 14 * phi + 6) * L ** 2 / 4
    mt = c * np.array([[m11, m12, m13, m14],
                       [m12, m22, -m14, m24],
                       [m13, -m14, m11, -m12],
                       [m14, m24, -m12, m22]])
    rho_i = p.mass_kg_per_m / p.area_m2 * p.inertia_m4
    cr = rho_i / ((1 + phi) ** 2 * 30 * L)
    r12 = (3 - 15 * phi) * L
    r22 = (4 + 5 * phi + 10 * phi ** 2) * L ** 2
    r24 = (-1 - 5 * phi + 5 * phi ** 2) * L ** 2
    mr = cr * np.array([[36, r12, -36, r12],
                        [r12, r22, -r12, r24],
                        [-36, -r12, 36, -r12],
                        [r12, r24, -r12, r22]])
    return k, mt + mr


def shape_functions(xi: np.ndarray, p: TrackParams) -> np.ndarray:
    """Displacement shape functions N(xi) of the element, shape (len(xi), 4) (Friedman-Kosmatka)."""
    L, phi = p.element_length_m, p.shear_parameter
    x = np.asarray(xi, dtype=float)[:, None]
    n = np.hstack([2 * x ** 3 - 3 * x ** 2 - phi * x + 1 + phi,
                   L * (x ** 3 - (2 + phi / 2) * x ** 2 + (1 + phi / 2) * x),
                   -2 * x ** 3 + 3 * x ** 2 + phi * x,
                   L * (x ** 3 - (1 - phi / 2) * x ** 2 - (phi / 2) * x)])
    return n / (1 + phi)


@dataclass(frozen=True, eq=False)
class TrackModes:
    """Modal model of the track seen by a moving contact point."""
    params: TrackParams
    omega_rad_s: np.ndarray          # (n_modes,)
    damping_ratio: np.ndarray        # (n_modes,)
    rail_shapes: np.ndarray          # (n_rail_dofs, n_modes), mass-normalised
    residual_compliance_m_per_n: float

    @property
    def n_modes(self) -> int:
        return self.omega_rad_s.size

    def mode_shapes_at(self, x_m: np.ndarray) -> np.ndarray:
        """Mode shapes at rail positions x (m from the left track end), shape (len(x), n_modes).

        Interpolated by a C2 cubic spline through the nodal rail deflections, not by the element
        shape functions: those are only C1 across nodes, so the contact-point compliance would
        ripple with the element length and a moving wheel would see a spurious line at V / L_e
        (fe-model findings). The spline keeps the truncated modal shapes smooth across nodes.
        """
        x = np.asarray(x_m, dtype=float)
        if x.size and (x.min() < 0 or x.max() > self.params.length_m):
            raise ValueError(f'contact position outside the track (0..{self.params.length_m} m)')
        return _rail_spline(self)(x)

    def static_compliance_modal(self, x_m: np.ndarray) -> np.ndarray:
        phi = self.mode_shapes_at(x_m)
        return (phi ** 2 / self.omega_rad_s ** 2).sum(axis=1)


def _spline_through_nodes(p: TrackParams, rail_shapes: np.ndarray) -> CubicSpline:
    x_nodes = np.arange(rail_shapes.shape[0] // 2) * p.element_length_m
    return CubicSpline(x_nodes, rail_shapes[0::2], axis=0)


@functools.lru_cache(maxsize=4)
def _rail_spline(modes: TrackModes) -> CubicSpline:
    return _spline_through_nodes(modes.params, modes.rail_shapes)


def assemble(p: TrackParams) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix, int]:
    """Global K, M, C; DOFs: rail (w, theta) per node, then one per sleeper. Returns (K, M, C, n_rail)."""
    p.validate()
    n_el = int(round(p.length_m / p.element_length_m))
    n_rail = 2 * (n_el + 1)
    per_bay = int(round(p.sleeper_spacing_m / p.element_length_m))
    sleeper_nodes = np.arange(per_bay // 2, n_el + 1, per_bay)     # sleepers at mid-bay offsets
    n = n_rail + sleeper_nodes.size
    ke, me = timoshenko_element(p)
    rows = (2 * np.arange(n_el)[:, None] + np.arange(4)[None, :])
    ii = np.repeat(rows, 4, axis=1).ravel()
    jj = np.tile(rows, (1, 4)).ravel()
    k = sp.coo_matrix((np.tile(ke.ravel(), n_el), (ii, jj)), shape=(n, n)).tolil()
    m = sp.coo_matrix((np.tile(me.ravel(), n_el), (ii, jj)), shape=(n, n)).tolil()
    c = sp.lil_matrix((n, n))
    for s_idx, node in enumerate(sleeper_nodes):
        r, sl = 2 * node, n_rail + s_idx
        for mat, val in ((k, p.pad_stiffness_n_per_m), (c, p.pad_damping_ns_per_m)):
            mat[r, r] += val
            mat[sl, sl] += val
            mat[r, sl] -= val
            mat[sl, r] -= val
        k[sl, sl] += p.ballast_stiffness_n_per_m
        c[sl, sl] += p.ballast_damping_ns_per_m
        m[sl, sl] += p.sleeper_mass_kg
    # absorbing end zones: dashpots to ground on the rail, ramped in quadratically
    x_nodes = np.arange(n_el + 1) * p.element_length_m
    if p.end_zone_m > 0 and p.end_damping_ns_per_m2 > 0:
        depth = np.maximum(p.end_zone_m - np.minimum(x_nodes, p.length_m - x_nodes), 0.0) / p.end_zone_m
        for node in np.nonzero(depth)[0]:
            c[2 * node, 2 * node] += p.end_damping_ns_per_m2 * p.element_length_m * depth[node] ** 2
    return k.tocsr(), m.tocsr(), c.tocsr(), n_rail


@functools.lru_cache(maxsize=4)
def track_modes(p: TrackParams) -> TrackModes:
    """Mass-normalised modes below p.max_mode_hz (cached per parameter set)."""
    k, m, c, n_rail = assemble(p)
    n = k.shape[0]
    omega_max = 2 * math.pi * p.max_mode_hz
    vals, vecs = _modes_below(k, m, omega_max ** 2)
    omega = np.sqrt(np.maximum(vals, 0.0))
    cm = vecs.T @ (c @ vecs)
    zeta = np.diag(cm) / (2 * omega)
    rail_shapes = np.ascontiguousarray(vecs[:n_rail])
    # residual compliance: exact static compliance minus the modal sum, averaged over one bay
    # in the middle of the track (it varies by a few per cent between sleeper and mid-span)
    x_mid = (p.n_bays // 2) * p.sleeper_spacing_m
    xs = x_mid + np.linspace(0, p.sleeper_spacing_m, 7)[:-1]
    lu = spla.splu(k.tocsc())
    exact = []
    for x in xs:
        e = int(x / p.element_length_m)
        xi = x / p.element_length_m - e
        f = np.zeros(n)
        f[2 * e:2 * e + 4] = shape_functions(np.array([xi]), p)[0]
        exact.append(f @ lu.solve(f))
    modal = (_spline_through_nodes(p, rail_shapes)(xs) ** 2 / omega ** 2).sum(axis=1)
    residual = float(np.mean(np.array(exact) - modal))
    return TrackModes(p, omega, zeta, rail_shapes, max(residual, 0.0))


def _modes_below(k: sp.csr_matrix, m: sp.csr_matrix, lam_max: float) -> tuple[np.ndarray, np.ndarray]:
    """All eigenpairs K v = lam M v with lam < lam_max, M-normalised, ascending.

    Shift-invert Lanczos (ARPACK) from just below zero, asking for more pairs until the largest
    one found lies above lam_max; small models use dense LAPACK. The Lanczos start vector is fixed
    (ARPACK's default is random), so every process computes the same modes to the last bit and a
    passage is bit-identical whichever process synthesizes it (the passage cache relies on it)."""
    n = k.shape[0]
    if n <= 600:
        return sla.eigh(k.toarray(), m.toarray(), subset_by_value=(-np.inf, lam_max))
    want = 256
    while True:
        want = min(want, n - 2)
        vals, vecs = spla.eigsh(k.tocsc(), k=want, M=m.tocsc(), sigma=-1.0, which='LM', v0=np.ones(n))
        order = np.argsort(vals)
        vals, vecs = vals[order], vecs[:, order]
        if vals[-1] >= lam_max or want == n - 2:
            break
        want *= 2
    keep = vals < lam_max
    vals, vecs = vals[keep], vecs[:, keep]
    vecs = vecs / np.sqrt(np.einsum('ij,ij->j', vecs, m @ vecs))
    return vals, vecs
