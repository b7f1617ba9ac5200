"""Local east/north plane for the localizer (pyproj transverse Mercator centred on an origin).

Scale k = 1 on the central meridian; at 100 km east or west of it the scale error is about 1e-4
(0.1 mm per metre), well below the odometer's, and the fusion filter's scale state absorbs it.
Headings are degrees clockwise from north; in the plane, a heading h is the unit vector
(sin h, cos h) in (east, north).
"""
from __future__ import annotations

import math

import numpy as np
from pyproj import Transformer


class LocalPlane:
    """WGS84 latitude/longitude <-> metres east/north of ``(lat0_deg, lon0_deg)``."""

    def __init__(self, lat0_deg: float, lon0_deg: float) -> None:
        self.lat0_deg = float(lat0_deg)
        self.lon0_deg = float(lon0_deg)
        proj = (f'+proj=tmerc +lat_0={self.lat0_deg!r} +lon_0={self.lon0_deg!r} +k=1 +x_0=0 +y_0=0 '
                '+ellps=WGS84 +units=m +no_defs')
        self._fwd = Transformer.from_crs('EPSG:4326', proj, always_xy=True)
        self._inv = Transformer.from_crs(proj, 'EPSG:4326', always_xy=True)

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
