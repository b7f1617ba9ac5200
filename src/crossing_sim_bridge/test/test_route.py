"""Route geometry (geodesic polyline) and closed-form kinematics of the speed profile."""
import numpy as np
import pytest
from pyproj import Geod

from crossing_sim_bridge.kinematics import Kinematics
from crossing_sim_bridge.route import Route, bearing_deg, offset_latlon

POINTS = [[52.0900, 5.1100], [52.0914, 5.1123], [52.0919, 5.1137]]


def test_length_and_positions_follow_the_geodesic():
    route = Route(POINTS)
    geod = Geod(ellps='WGS84')
    legs = [geod.inv(a[1], a[0], b[1], b[0])[2] for a, b in zip(POINTS[:-1], POINTS[1:])]
    assert route.length_m == pytest.approx(sum(legs), abs=1e-6)
    lat, lon, heading = route.position([0.0, legs[0], route.length_m])
    assert np.allclose(lat, [p[0] for p in POINTS], atol=1e-9)
    assert np.allclose(lon, [p[1] for p in POINTS], atol=1e-9)
    assert heading[0] == pytest.approx(bearing_deg(*POINTS[0], *POINTS[1]), abs=1e-6)


def test_project_inverts_position_and_measures_the_lateral_offset():
    route = Route(POINTS)
    for s in (10.0, 150.0, 300.0):
        lat, lon, heading = route.position(s)
        s_back, lateral = route.project(float(lat[0]), float(lon[0]))
        assert s_back == pytest.approx(s, abs=0.01) and lateral < 0.01
        # 4 m to the right of the track
        east = 4.0 * np.cos(np.radians(heading[0]))
        north = -4.0 * np.sin(np.radians(heading[0]))
        lat2, lon2 = offset_latlon(lat, lon, east, north)
        s2, lateral2 = route.project(float(lat2[0]), float(lon2[0]))
        assert s2 == pytest.approx(s, abs=0.05) and lateral2 == pytest.approx(4.0, abs=0.05)


@pytest.mark.parametrize('points, message', [
    ([[52.0, 5.0]], 'at least 2 points'),
    ([[52.0, 5.0], [52.0, 5.0]], 'coincide'),
    ([[95.0, 5.0], [52.0, 5.0]], 'degrees'),
])
def test_bad_routes(points, message):
    with pytest.raises(ValueError, match=message):
        Route(points)


def _numeric_distance(kin: Kinematics, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, t_end, 200001)
    _, v = kin.state(t)
    p = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    return t, p


@pytest.mark.parametrize('along, profile', [
    ('distance', [(0, 7.78), (150, 7.78), (220, 10.0), (400, 6.0)]),
    ('time', [(0, 5.0), (10, 12.0), (30, 8.0)]),
    ('distance', [(20, 9.0)]),
])
def test_kinematics_is_the_integral_of_its_speed_and_inverts(along, profile):
    kin = Kinematics(profile, along=along)
    t, p_num = _numeric_distance(kin, 60.0)
    p, v = kin.state(t)
    assert np.max(np.abs(p - p_num)) < 1e-3
    assert np.all(v > 0)
    assert np.allclose(kin.time_at(p), t, atol=1e-6)
    # the speed at the breakpoints is the profile's
    x = np.array([b[0] for b in profile], dtype=float)
    speeds = np.array([b[1] for b in profile])
    at = kin.speed_at_distance(x) if along == 'distance' else kin.state(x)[1]
    assert np.allclose(at, speeds, rtol=1e-9)


@pytest.mark.parametrize('profile, message', [
    ([(0, 5.0), (10, 0.0)], 'speed must be > 0'),
    ([(0, 5.0), (0, 6.0)], 'strictly increase'),
    ([], 'at least one'),
])
def test_bad_profiles(profile, message):
    with pytest.raises(ValueError, match=message):
        Kinematics(profile)
