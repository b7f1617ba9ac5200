"""Route geometry: a WGS84 lat/lon polyline with along-route distance (thesis 4.2.1: the GPS
antenna on the roof records the train's position; the crossing register gives nose-tip lat/lon).

Distances and azimuths are geodesic (pyproj `Geod`, WGS84). The along-route coordinate `s_m`
runs from the first point (s = 0) to the last (s = `length_m`); headings are degrees clockwise
from true north in the direction of increasing `s_m`.

With ``corner_radius_m`` > 0 every interior vertex becomes a circular arc of that radius tangent to
both legs (track has no kinks: a polyline vertex would be a heading step no train can run). The
route is then laid out in an azimuthal-equidistant plane centred on its first point (straight
lines there differ from geodesics by millimetres over a few km), and a corner whose arc does not
fit between its neighbours is an error.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from pyproj import Geod, Transformer

_GEOD = Geod(ellps='WGS84')


class Route:
    """Polyline of (lat, lon) points, with its vertices rounded to arcs of `corner_radius_m` (0: a
    plain geodesic polyline); vectorized position/heading lookup by along-route distance."""

    def __init__(self, points_latlon: Sequence[Sequence[float]], corner_radius_m: float = 0.0) -> None:
        pts = np.asarray(points_latlon, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError('route points must be a list of [lat, lon] pairs')
        if len(pts) < 2:
            raise ValueError(f'route needs at least 2 points, got {len(pts)}')
        if not np.all(np.isfinite(pts)) or np.any(np.abs(pts[:, 0]) > 90) or np.any(np.abs(pts[:, 1]) > 180):
            raise ValueError('route points must be finite [lat, lon] in degrees (|lat| <= 90, |lon| <= 180)')
        if not (math.isfinite(corner_radius_m) and corner_radius_m >= 0):
            raise ValueError(f'corner radius must be >= 0 m, got {corner_radius_m!r}')
        self.lat_deg = pts[:, 0]
        self.lon_deg = pts[:, 1]
        self.corner_radius_m = float(corner_radius_m)
        az, _, dist = _GEOD.inv(self.lon_deg[:-1], self.lat_deg[:-1], self.lon_deg[1:], self.lat_deg[1:])
        dist = np.atleast_1d(np.asarray(dist, dtype=np.float64))
        if np.any(dist <= 0.01):
            i = int(np.argmax(dist <= 0.01))
            raise ValueError(f'route points {i} and {i + 1} coincide (segment of {dist[i]:.3f} m)')
        self._seg_az_deg = np.atleast_1d(np.asarray(az, dtype=np.float64))
        self._seg_len_m = dist
        self._seg_start_m = np.concatenate([[0.0], np.cumsum(dist)[:-1]])
        self.length_m = float(np.sum(dist))
        self._arcs: _ArcPath | None = None
        if self.corner_radius_m > 0 and len(pts) > 2:
            self._arcs = _ArcPath(self.lat_deg, self.lon_deg, self.corner_radius_m)
            self.length_m = self._arcs.length_m

    def _segment(self, s_m: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self._seg_start_m, s_m, side='right') - 1, 0, len(self._seg_len_m) - 1)

    def position(self, s_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lat_deg, lon_deg, heading_deg) at along-route distances `s_m` (extrapolated beyond the ends)."""
        s = np.atleast_1d(np.asarray(s_m, dtype=np.float64))
        if self._arcs is not None:
            return self._arcs.position(s)
        i = self._segment(s)
        lon, lat, back_az = _GEOD.fwd(self.lon_deg[i], self.lat_deg[i], self._seg_az_deg[i],
                                      s - self._seg_start_m[i])
        heading = (np.asarray(back_az) + 180.0) % 360.0
        return np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64), heading

    def heading_deg(self, s_m: float) -> float:
        """Heading of increasing `s_m` at one point [deg clockwise from north]."""
        return float(self.position(s_m)[2][0])

    def project(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """Nearest point on the route: (s_m, lateral distance from the route in m)."""
        if self._arcs is not None:
            return self._arcs.project(lat_deg, lon_deg)
        n = len(self._seg_len_m)
        az, _, dist = _GEOD.inv(self.lon_deg[:-1], self.lat_deg[:-1], np.full(n, lon_deg), np.full(n, lat_deg))
        dist = np.atleast_1d(np.asarray(dist, dtype=np.float64))
        daz = np.radians(np.atleast_1d(az) - self._seg_az_deg)
        along = np.clip(dist * np.cos(daz), 0.0, self._seg_len_m)
        # lateral distance from the clamped foot point (planar within one short segment)
        lateral = np.hypot(dist * np.cos(daz) - along, dist * np.sin(daz))
        k = int(np.argmin(lateral))
        return float(self._seg_start_m[k] + along[k]), float(lateral[k])


class _ArcPath:
    """Lines and tangent circular arcs in an azimuthal-equidistant plane (x east, y north).

    Each element starts at along-route distance ``s0`` at point ``a`` with direction angle
    ``alpha0`` (mathematical: counter-clockwise from east); an arc turns by ``k * d / R`` after
    ``d`` metres (k = +1 left, -1 right) about its centre ``a + k R (-sin alpha0, cos alpha0)``."""

    def __init__(self, lat_deg: np.ndarray, lon_deg: np.ndarray, radius_m: float) -> None:
        self._fwd = Transformer.from_crs('EPSG:4326', f'+proj=aeqd +lat_0={lat_deg[0]} +lon_0={lon_deg[0]} '
                                         '+datum=WGS84 +units=m', always_xy=True)
        x, y = self._fwd.transform(lon_deg, lat_deg)
        p = np.column_stack([x, y])
        d = np.diff(p, axis=0)
        lengths = np.hypot(d[:, 0], d[:, 1])
        u = d / lengths[:, None]
        turn = np.arctan2(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0], np.sum(u[:-1] * u[1:], axis=1))
        if np.any(np.abs(turn) > math.radians(179.0)):
            i = int(np.argmax(np.abs(turn) > math.radians(179.0))) + 1
            raise ValueError(f'route point {i}: the route turns back on itself')
        tangent = np.concatenate([[0.0], radius_m * np.tan(np.abs(turn) / 2), [0.0]])   # per vertex
        for i, length in enumerate(lengths):
            if tangent[i] + tangent[i + 1] > length + 1e-9:
                raise ValueError(f'route points {i}-{i + 1}: the corner arcs of radius {radius_m:g} m need '
                                 f'{tangent[i] + tangent[i + 1]:.1f} m of this {length:.1f} m leg '
                                 f'(corner(s) of '
                                 f'{", ".join(f"{math.degrees(abs(t)):.1f}" for t in turn[max(i - 1, 0):i + 1])} deg); '
                                 f'use a smaller corner_radius_m or more room between the points')
        kinds, s0, a0, alpha0, lens = [], [], [], [], []
        s = 0.0
        for i, length in enumerate(lengths):
            alpha = math.atan2(u[i, 1], u[i, 0])
            start = p[i] + tangent[i] * u[i]
            line = length - tangent[i] - tangent[i + 1]
            kinds.append(0.0)
            s0.append(s)
            a0.append(start)
            alpha0.append(alpha)
            lens.append(line)
            s += line
            if i < len(turn):
                arc = radius_m * abs(turn[i])
                kinds.append(float(np.sign(turn[i])))
                s0.append(s)
                a0.append(p[i + 1] - tangent[i + 1] * u[i])
                alpha0.append(alpha)
                lens.append(arc)
                s += arc
        self.radius_m = radius_m
        self.length_m = float(s)
        self._k, self._s0 = np.array(kinds), np.array(s0)
        self._a, self._alpha0, self._len = np.array(a0), np.array(alpha0), np.array(lens)
        self._centre = self._a + (self._k * radius_m)[:, None] * np.column_stack(
            [-np.sin(self._alpha0), np.cos(self._alpha0)])

    def _xy(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i = np.clip(np.searchsorted(self._s0, s, side='right') - 1, 0, len(self._s0) - 1)
        d, k, a0 = s - self._s0[i], self._k[i], self._alpha0[i]
        alpha = a0 + k * d / self.radius_m
        line = self._a[i] + d[:, None] * np.column_stack([np.cos(a0), np.sin(a0)])
        arc = self._centre[i] - (k * self.radius_m)[:, None] * np.column_stack([-np.sin(alpha), np.cos(alpha)])
        xy = np.where((k == 0)[:, None], line, arc)
        return xy[:, 0], xy[:, 1], alpha

    def position(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, y, alpha = self._xy(s)
        lon, lat = self._fwd.transform(x, y, direction='INVERSE')
        # geodesic heading over a short chord (grid and true north differ slightly off the centre)
        x2, y2 = x + 0.05 * np.cos(alpha), y + 0.05 * np.sin(alpha)
        lon2, lat2 = self._fwd.transform(x2, y2, direction='INVERSE')
        az, _, _ = _GEOD.inv(lon, lat, lon2, lat2)
        return (np.atleast_1d(np.asarray(lat, dtype=np.float64)), np.atleast_1d(np.asarray(lon, dtype=np.float64)),
                np.atleast_1d(np.asarray(az, dtype=np.float64)) % 360.0)

    def project(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        px, py = self._fwd.transform(lon_deg, lat_deg)
        q = np.array([px, py])
        best = (math.inf, 0.0)
        for k, s0, a, a0, length, c in zip(self._k, self._s0, self._a, self._alpha0, self._len, self._centre):
            if k == 0:
                candidates = [float(np.clip((q - a) @ [math.cos(a0), math.sin(a0)], 0.0, length))]
            else:                              # angle turned from the arc's start to the point
                v = q - c
                ang = math.atan2(v[0], -v[1]) if k > 0 else math.atan2(-v[0], v[1])
                turned = ((k * (ang - a0)) % (2 * math.pi)) * self.radius_m
                candidates = [0.0, length] + ([turned] if turned <= length else [])
            for d in candidates:
                x, y, _ = self._xy(np.array([s0 + d]))
                dist = math.hypot(float(x[0]) - px, float(y[0]) - py)
                if dist < best[0]:
                    best = (dist, s0 + d)
        return float(best[1]), float(best[0])


def bearing_deg(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Initial geodesic azimuth from point 1 to point 2 [deg clockwise from north, 0..360)."""
    az, _, _ = _GEOD.inv(lon1, lat1, lon2, lat2)
    return float(az) % 360.0


def offset_latlon(lat_deg, lon_deg, east_m, north_m) -> tuple[np.ndarray, np.ndarray]:
    """Move points by local east/north offsets (GPS noise); exact enough for metres."""
    az = np.degrees(np.arctan2(east_m, north_m))
    dist = np.hypot(east_m, north_m)
    lon, lat, _ = _GEOD.fwd(lon_deg, lat_deg, az, dist)
    return np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64)
