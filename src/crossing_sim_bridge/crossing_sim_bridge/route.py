"""Route geometry: a WGS84 lat/lon polyline with along-route distance (thesis 4.2.1: the GPS
antenna on the roof records the train's position; the crossing register gives nose-tip lat/lon).

Distances and azimuths are geodesic (pyproj `Geod`, WGS84). The along-route coordinate `s_m`
runs from the first point (s = 0) to the last (s = `length_m`); headings are degrees clockwise
from true north in the direction of increasing `s_m`.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from pyproj import Geod

_GEOD = Geod(ellps='WGS84')


class Route:
    """Polyline of (lat, lon) points; vectorized position/heading lookup by along-route distance."""

    def __init__(self, points_latlon: Sequence[Sequence[float]]) -> None:
        pts = np.asarray(points_latlon, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError('route points must be a list of [lat, lon] pairs')
        if len(pts) < 2:
            raise ValueError(f'route needs at least 2 points, got {len(pts)}')
        if not np.all(np.isfinite(pts)) or np.any(np.abs(pts[:, 0]) > 90) or np.any(np.abs(pts[:, 1]) > 180):
            raise ValueError('route points must be finite [lat, lon] in degrees (|lat| <= 90, |lon| <= 180)')
        self.lat_deg = pts[:, 0]
        self.lon_deg = pts[:, 1]
        az, _, dist = _GEOD.inv(self.lon_deg[:-1], self.lat_deg[:-1], self.lon_deg[1:], self.lat_deg[1:])
        dist = np.atleast_1d(np.asarray(dist, dtype=np.float64))
        if np.any(dist <= 0.01):
            i = int(np.argmax(dist <= 0.01))
            raise ValueError(f'route points {i} and {i + 1} coincide (segment of {dist[i]:.3f} m)')
        self._seg_az_deg = np.atleast_1d(np.asarray(az, dtype=np.float64))
        self._seg_len_m = dist
        self._seg_start_m = np.concatenate([[0.0], np.cumsum(dist)[:-1]])
        self.length_m = float(np.sum(dist))

    def _segment(self, s_m: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self._seg_start_m, s_m, side='right') - 1, 0, len(self._seg_len_m) - 1)

    def position(self, s_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lat_deg, lon_deg, heading_deg) at along-route distances `s_m` (extrapolated beyond the ends)."""
        s = np.atleast_1d(np.asarray(s_m, dtype=np.float64))
        i = self._segment(s)
        lon, lat, back_az = _GEOD.fwd(self.lon_deg[i], self.lat_deg[i], self._seg_az_deg[i],
                                      s - self._seg_start_m[i])
        heading = (np.asarray(back_az) + 180.0) % 360.0
        return np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64), heading

    def heading_deg(self, s_m: float) -> float:
        """Heading of increasing `s_m` at one point [deg clockwise from north]."""
        return float(self.position(s_m)[2][0])

    def project(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """Nearest point on the route: (s_m, lateral distance from the polyline in m)."""
        n = len(self._seg_len_m)
        az, _, dist = _GEOD.inv(self.lon_deg[:-1], self.lat_deg[:-1], np.full(n, lon_deg), np.full(n, lat_deg))
        dist = np.atleast_1d(np.asarray(dist, dtype=np.float64))
        daz = np.radians(np.atleast_1d(az) - self._seg_az_deg)
        along = np.clip(dist * np.cos(daz), 0.0, self._seg_len_m)
        # lateral distance from the clamped foot point (planar within one short segment)
        lateral = np.hypot(dist * np.cos(daz) - along, dist * np.sin(daz))
        k = int(np.argmin(lateral))
        return float(self._seg_start_m[k] + along[k]), float(lateral[k])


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
