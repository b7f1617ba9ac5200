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


def test_corner_radius_makes_every_vertex_a_tangent_arc():
    route = Route(POINTS, corner_radius_m=400.0)
    s = np.arange(0.0, route.length_m, 0.5)
    lat, lon, heading = route.position(s)
    step = (np.diff(heading) + 180.0) % 360.0 - 180.0
    assert np.max(np.abs(step)) < np.degrees(0.5 / 400.0) * 1.01      # no kink anywhere
    turning = np.abs(step) > 1e-3
    assert np.median(np.abs(step[turning])) == pytest.approx(np.degrees(0.5 / 400.0), rel=1e-3)   # curvature 1/R
    geod = Geod(ellps='WGS84')
    chord = geod.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])[2]
    assert np.allclose(chord, 0.5, atol=1e-3)                          # s is the distance along it
    total = (heading[-1] - heading[0] + 180.0) % 360.0 - 180.0
    plain = Route(POINTS)
    assert total == pytest.approx((plain.heading_deg(plain.length_m) - plain.heading_deg(0.0) + 180) % 360 - 180,
                                  abs=0.05)
    on_arc = s[1:][turning]
    for si in (20.0, float(on_arc[len(on_arc) // 2]), route.length_m - 20.0):   # on a line and an arc
        la, lo, h = route.position(si)
        back, lateral = route.project(float(la[0]), float(lo[0]))
        assert back == pytest.approx(si, abs=1e-3) and lateral < 1e-3
        east, north = 3.0 * np.cos(np.radians(h[0])), -3.0 * np.sin(np.radians(h[0]))
        la2, lo2 = offset_latlon(la, lo, east, north)
        back, lateral = route.project(float(la2[0]), float(lo2[0]))
        assert back == pytest.approx(si, abs=0.02) and lateral == pytest.approx(3.0, abs=0.02)


def test_a_corner_that_cannot_fit_is_an_error():
    with pytest.raises(ValueError, match='corner arcs of radius 5000 m need'):
        Route(POINTS, corner_radius_m=5000.0)


def test_motion_brakes_dwells_and_accelerates_back():
    from crossing_sim_bridge.kinematics import Motion
    kin = Motion(Kinematics([(0, 10.0), (500, 20.0)]), [(800.0, 30.0), (900.0, 5.0), (1500.0, 120.0)], 0.5)
    t = np.linspace(0.0, 500.0, 500001)
    p, v = kin.state(t)
    p_num = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    assert np.max(np.abs(p - p_num)) < 1e-3 and np.all(np.diff(p) >= 0) and np.all(v >= 0)
    assert np.max(np.abs(np.diff(v))) <= 0.5 * (t[1] - t[0]) * 1.001       # |a| <= decel: no speed step
    moving = v > 0.01
    assert np.allclose(kin.time_at(p[moving]), t[moving], atol=1e-6)
    for (a, b), (at, dwell) in zip(kin.stop_windows_s, [(800.0, 30.0), (900.0, 5.0), (1500.0, 120.0)]):
        assert b - a == pytest.approx(dwell)
        inside = (t > a) & (t < b)
        assert np.all(p[inside] == at) and np.all(v[inside] == 0.0)
    with pytest.raises(ValueError, match='no room to brake'):
        Motion(Kinematics([(0, 20.0)]), [(100.0, 10.0)], 0.5)
