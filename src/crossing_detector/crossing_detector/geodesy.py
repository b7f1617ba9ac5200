"""Local east/north plane for the localizer (pyproj transverse Mercator centred on an origin).

Scale k = 1 on the central meridian; at 100 km east or west of it the scale error is about 1e-4
(0.1 mm per metre), well below the odometer's, and the fusion filter's scale state absorbs it.
Headings are degrees clockwise from north; in the plane, a heading h is the unit vector
(sin h, cos h) in (east, north).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from pyproj import Transformer


@lru_cache(maxsize=32)
def _transformers(lat0_deg: float, lon0_deg: float) -> tuple[Transformer, Transformer]:
    """(to the plane, back) of an origin. Creating a pair costs ~20 ms (PROJ's database), a third
    of a short run's batch time; a fleet worker reuses the pair for every run of one register.
    pyproj's Transformer is thread-safe (pyproj >= 3.1)."""
    proj = (f'+proj=tmerc +lat_0={lat0_deg!r} +lon_0={lon0_deg!r} +k=1 +x_0=0 +y_0=0 '
            '+ellps=WGS84 +units=m +no_defs')
    return (Transformer.from_crs('EPSG:4326', proj, always_xy=True),
            Transformer.from_crs(proj, 'EPSG:4326', always_xy=True))


class LocalPlane:
    """WGS84 latitude/longitude <-> metres east/north of ``(lat0_deg, lon0_deg)``."""

    def __init__(self, lat0_deg: float, lon0_deg: float) -> None:
        self.lat0_deg = float(lat0_deg)
        self.lon0_deg = float(lon0_deg)
        self._fwd, self._inv = _transformers(self.lat0_deg, self.lon0_deg)

    def to_en(self, lat_deg, lon_deg):
        """(east_m, north_m) of points given in degrees (scalars or arrays)."""
        e, n = self._fwd.transform(lon_deg, lat_deg)
        return e, n

    def to_latlon(self, east_m, north_m):
        """(lat_deg, lon_deg) of plane points."""
        lon, lat = self._inv.transform(east_m, north_m)
        return lat, lon


def heading_unit(heading_rad):
    """Unit vector(s) (east, north) of heading(s) in radians clockwise from north."""
    h = np.asarray(heading_rad, dtype=float)
    return np.stack([np.sin(h), np.cos(h)], axis=-1)


def wrap_angle(a_rad: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return math.atan2(math.sin(a_rad), math.cos(a_rad))


def en_heading_rad(d_east: float, d_north: float) -> float:
    """Heading (radians clockwise from north) of a displacement."""
    return math.atan2(d_east, d_north)
