"""Route scenario files: parsing and validation (the commented reference is
`config/scenario_example.yaml`). The data model is in `scenario_model`, the YAML reading helpers
in `scenario_yaml`; the model's names are importable from here as before.

A scenario describes one measurement run of the ABA coach (thesis 4.2.1: axle-box
accelerometers at 25.6 kHz, a roof GPS antenna, a tachometer) over a virtual route with
crossings whose state is known, so the onboard chain can be scored against the truth.

Every error names the offending key path (``crossings[2].state: ...``); unknown keys are errors
(a typo must not silently fall back to a default). A scenario may start from another one with
``base: other.yaml`` (relative to the file): mappings are merged key by key and ``crossings``
entries whose ``id`` exists in the base update that crossing (how ``scenario_demo_repaired.yaml``
re-runs the demo route after the repair of thesis 5.4).
"""
from __future__ import annotations

from pathlib import Path
from typing import cast

from aba_acquisition.channels import AXES, SIDES, ChannelInfo

from .kinematics import ALONG, Kinematics, Motion
from .route import Route
from .scenario_model import (DEFAULT_CORNER_RADIUS_M, DIRECTIONS, KMH, MAX_RUN_DURATION_S, MIN_CORNER_RADIUS_M,
                             MIN_SPEED_MPS, ORIENTATIONS, Coach, CrossingSpec, GpsSpec, Scenario, ScenarioError,
                             SynthesisSpec, TachoSpec, WeldSpec)
from .scenario_yaml import _non_negative, _pair_list, _positive, _read_yaml, _Section, _start_time_ns

__all__ = ['DEFAULT_CORNER_RADIUS_M', 'DIRECTIONS', 'KMH', 'MAX_RUN_DURATION_S', 'MIN_CORNER_RADIUS_M',
           'MIN_SPEED_MPS', 'ORIENTATIONS', 'Coach', 'CrossingSpec', 'GpsSpec', 'Scenario', 'ScenarioError',
           'SynthesisSpec', 'TachoSpec', 'WeldSpec', 'load_scenario', 'scenario_from_dict']


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file (FE file paths are relative to it)."""
    path = Path(path)
    data = _read_yaml(path)
    try:
        return scenario_from_dict(data, base_dir=path.resolve().parent, source=str(path))
    except ScenarioError as exc:
        raise ScenarioError(f'{path}: {exc}') from None


def _known_states() -> tuple[str, ...]:
    from .synthesis import STATES
    return tuple(STATES)


def _read_channels(coach: _Section) -> tuple[ChannelInfo, ...]:
    raw = coach.items('channels')
    channels = []
    for i, item in enumerate(raw):
        sec = _Section(item, f'{coach.key("channels")}[{i}]')
        try:
            ch = ChannelInfo(name=sec.text('name'), axle=sec.integer('axle', minimum=1),
                             side=sec.text('side', choices=SIDES), axis=sec.text('axis', 'vertical', AXES),
                             offset_from_gps_m=sec.number('offset_from_gps_m'),
                             range_mps2=sec.number('range_mps2', 500.0, _positive, '> 0'))
        except ValueError as exc:
            if isinstance(exc, ScenarioError):
                raise
            raise ScenarioError(f'{sec.path}: {exc}') from None
        sec.done()
        channels.append(ch)
    key = coach.key('channels')
    names = [c.name for c in channels]
    if len(set(names)) != len(names):
        raise ScenarioError(f'{key}: channel names must be unique, got {names}')
    offsets: dict[int, float] = {}
    for c in channels:
        if offsets.setdefault(c.axle, c.offset_from_gps_m) != c.offset_from_gps_m:
            raise ScenarioError(f'{key}: channels of axle {c.axle} have different offset_from_gps_m '
                                f'({offsets[c.axle]} and {c.offset_from_gps_m}); one axle has one position')
    vertical = {(c.axle, c.side) for c in channels if c.axis == 'vertical'}
    axles = sorted({a for a, _ in vertical})
    if len(axles) < 2 or not all((a, s) in vertical for a in axles[:2] for s in SIDES):
        raise ScenarioError(f'{key}: need vertical channels on both sides of at least two axles '
                            f'(thesis 4.2.1, 4.3.3), got {sorted(vertical)}')
    if len(set(offsets.values())) != len(offsets):
        raise ScenarioError(f'{key}: two axles share one offset_from_gps_m')
    return tuple(channels)


def scenario_from_dict(data: dict, base_dir: Path | str = '.', source: str = '<dict>') -> Scenario:
    """Validate a scenario mapping (as read from YAML) into a `Scenario`."""
    base_dir = Path(base_dir)
    top = _Section(data, '')
    name = top.text('name', Path(source).stem)
    seed = top.integer('seed', 1, minimum=0)
    start_ns = _start_time_ns(top.raw('start_time', '2026-03-01T10:00:00Z'), 'start_time')
    fs = top.number('sample_rate_hz', 25600.0, lambda v: v > 6000.0,
                    '> 6000 Hz (the plain-track vibration reaches 3 kHz, thesis 4.2.1)')
    block_samples = top.integer('block_samples', 1280, minimum=16)

    rsec = top.section('route')
    points = _pair_list(rsec.items('points'), rsec.key('points'))
    radius = rsec.number('corner_radius_m', DEFAULT_CORNER_RADIUS_M, lambda v: v >= MIN_CORNER_RADIUS_M,
                         f'>= {MIN_CORNER_RADIUS_M:g} m (no running line is tighter)')
    try:
        route = Route(points, corner_radius_m=radius)
    except ValueError as exc:
        raise ScenarioError(f'{rsec.key("points")}: {exc}') from None
    direction = rsec.text('direction', 'forward', DIRECTIONS)
    sign = 1 if direction == 'forward' else -1
    default_start, default_end = (0.0, route.length_m) if direction == 'forward' else (route.length_m, 0.0)
    start_m = rsec.number('start_m', default_start)
    reverse_at = rsec.raw('reverse_at_m', None)
    if reverse_at is not None:
        reverse_at = rsec.number('reverse_at_m')
        if 'end_m' in rsec.data:
            raise ScenarioError(f'{rsec.key("end_m")}: not with reverse_at_m (the run returns to start_m)')
    end_m = rsec.number('end_m', default_end) if reverse_at is None else start_m
    for k, v in (('start_m', start_m), ('end_m', end_m), ('reverse_at_m', reverse_at)):
        if v is not None and not 0.0 <= v <= route.length_m:
            raise ScenarioError(f'{rsec.key(k)}: {v:g} m is off the route (length {route.length_m:.1f} m)')
    far_m = end_m if reverse_at is None else reverse_at       # the run's far end
    far_key = 'end_m' if reverse_at is None else 'reverse_at_m'
    if (far_m - start_m) * sign <= 0:
        raise ScenarioError(f'{rsec.key(far_key)}: {far_m:g} m does not lie {direction} of start_m {start_m:g} m')
    reverse_dwell = rsec.number('reverse_dwell_s', 20.0, _non_negative, '>= 0')
    altitude_m = rsec.number('altitude_m', 0.0)
    rsec.done()

    ssec = top.section('speed')
    along = ssec.text('along', 'distance', ALONG)
    unit = ssec.text('unit', 'km/h', ('km/h', 'm/s'))
    profile = _pair_list(ssec.items('profile'), ssec.key('profile'))
    if not profile:
        raise ScenarioError(f'{ssec.key("profile")}: needs at least one [{along}, speed] point')
    factor = KMH if unit == 'km/h' else 1.0
    for i, (_, v) in enumerate(profile):
        if not v * factor >= MIN_SPEED_MPS:
            raise ScenarioError(f'{ssec.key("profile")}[{i}]: speed {v:g} {unit} is below the minimum '
                                f'{MIN_SPEED_MPS / factor:.3g} {unit}')
    try:
        profile_kin = Kinematics([(x, v * factor) for x, v in profile], along=along)
    except ValueError as exc:
        raise ScenarioError(f'{ssec.key("profile")}: {exc}') from None
    decel = ssec.number('decel_mps2', 0.5, lambda v: 0 < v <= 3.0, 'in (0, 3] m/s^2')
    stops = []                                   # (travelled distance, dwell, key)
    lo, hi = sorted((start_m, far_m))
    for i, item in enumerate(ssec.items('stops', [])):
        st = _Section(item, f'{ssec.key("stops")}[{i}]')
        at = st.number('at_m')
        dwell = st.number('dwell_s', check=_positive, check_text='> 0 (a stop stands still)')
        st.done()
        if not lo < at < hi:
            raise ScenarioError(f'{st.key("at_m")}: {at:g} m is not inside the run ({lo:g}-{hi:g} m along the '
                                f'route{"" if reverse_at is None else ", on the way to the reversal"})')
        stops.append((abs(at - start_m), dwell, st.path))
    if reverse_at is not None:
        stops.append((abs(reverse_at - start_m), reverse_dwell, rsec.key('reverse_at_m')))
    stops.sort()
    try:
        kin = Motion(profile_kin, [(p, d) for p, d, _ in stops], decel)
    except ValueError as exc:
        raise ScenarioError(f'{ssec.key("stops")}: {exc}') from None
    travelled_m = 2.0 * abs(reverse_at - start_m) if reverse_at is not None else abs(end_m - start_m)
    run_s = float(kin.time_at(travelled_m))     # with the stops' dwell
    if not run_s <= MAX_RUN_DURATION_S:
        raise ScenarioError(f'{ssec.key("profile")}: the run would last {run_s / 3600:.1f} h, more than '
                            f'{MAX_RUN_DURATION_S / 3600:g} h; shorten it (route start_m/end_m) or speed up')
    ssec.done()

    csec = top.section('coach')
    coach = Coach(channels=_read_channels(csec), front_leading=csec.flag('front_leading', True),
                  wheel_diameter_m=csec.number('wheel_diameter_m', 0.92, _positive, '> 0'),
                  wheel_diameter_error=csec.number('wheel_diameter_error', 0.0, lambda v: -0.1 < v < 0.1,
                                                   'within (-0.1, 0.1)'),
                  rear_wheel_gain=csec.number('rear_wheel_gain', 0.76, _non_negative, '>= 0'),
                  longitudinal_gain=csec.number('longitudinal_gain', 0.3, _non_negative, '>= 0'))
    csec.done()

    ysec = top.section('synthesis')
    synthesis = SynthesisSpec(before_m=ysec.number('before_m', 1.5, _positive, '> 0'),
                              after_m=ysec.number('after_m', 2.5, _positive, '> 0'),
                              speed_step_mps=ysec.number('speed_step_mps', 0.05, _positive, '> 0'),
                              gain_sigma=ysec.number('gain_sigma', 0.05, lambda v: 0 <= v < 0.5, 'in [0, 0.5)'))
    ysec.done()

    crossings = _read_crossings(top, route, base_dir, start_m, far_m, synthesis)

    wsec = top.section('welds')
    bands = _pair_list(wsec.items('bands_hz', [[60.0, 150.0], [700.0, 1100.0]]), wsec.key('bands_hz'))
    for i, (lo, hi) in enumerate(bands):
        if not 0 < lo < hi < fs / 2:
            raise ScenarioError(f'{wsec.key("bands_hz")}[{i}]: need 0 < low < high < fs/2, got [{lo:g}, {hi:g}]')
    beside = wsec.items('beside_crossings_m', [-4.8, 6.6])
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in beside):
        raise ScenarioError(f'{wsec.key("beside_crossings_m")}: expected a list of numbers')
    welds = WeldSpec(spacing_m=wsec.number('spacing_m', 30.0, _non_negative, '>= 0'),
                     jitter_m=wsec.number('jitter_m', 4.0, _non_negative, '>= 0'),
                     amplitude_mps2=wsec.number('amplitude_mps2', 60.0, _non_negative, '>= 0'),
                     ref_speed_mps=wsec.number('ref_speed_mps', 10.0, _positive, '> 0'),
                     beside_crossings_m=tuple(float(x) for x in beside),
                     clear_of_crossings_m=wsec.number('clear_of_crossings_m', 3.0, _non_negative, '>= 0'),
                     bands_hz=cast(tuple[tuple[float, float], ...], tuple(bands)))   # _pair_list: n=2
    if 0 < welds.spacing_m <= 2 * welds.jitter_m:
        raise ScenarioError(f'{wsec.key("jitter_m")}: must be below half of spacing_m')
    wsec.done()

    bsec = top.section('background')
    level = bsec.number('level', 1.0, _non_negative, '>= 0')
    bsec.done()

    gsec = top.section('gps')
    outages = _pair_list(gsec.items('outages', []), gsec.key('outages'))
    jumps = _pair_list(gsec.items('jumps', []), gsec.key('jumps'), n=4)
    for gkey, spans in (('outages', outages), ('jumps', jumps)):
        for i, (s, d, *_) in enumerate(spans):
            if s < 0 or d <= 0:
                raise ScenarioError(f'{gsec.key(gkey)}[{i}]: need start_s >= 0 and duration_s > 0')
            if s >= run_s:
                raise ScenarioError(f'{gsec.key(gkey)}[{i}]: start_s {s:g} s is after the end of the run '
                                    f'({run_s:.1f} s)')
    gps = GpsSpec(rate_hz=gsec.number('rate_hz', 10.0, lambda v: 0 < v <= 50, 'in (0, 50]'),
                  sigma_m=gsec.number('sigma_m', 1.5, _non_negative, '>= 0'),
                  correlation_s=gsec.number('correlation_s', 5.0, _non_negative, '>= 0'),
                  velocity_sigma_mps=gsec.number('velocity_sigma_mps', 0.05, _non_negative, '>= 0'),
                  outages=cast(tuple[tuple[float, float], ...], tuple(outages)),   # _pair_list: n=2
                  jumps=cast(tuple[tuple[float, float, float, float], ...], tuple(jumps)))   # n=4
    gsec.done()

    tsec = top.section('tacho')
    tacho = TachoSpec(rate_hz=tsec.number('rate_hz', 50.0, lambda v: 0 < v <= 1000, 'in (0, 1000]'),
                      pulses_per_revolution=tsec.integer('pulses_per_revolution', 100, minimum=1))
    tsec.done()
    top.done()

    return Scenario(name=name, source=source, seed=seed, start_time_ns=start_ns, sample_rate_hz=fs,
                    block_samples=block_samples, route=route, direction=direction, start_m=start_m,
                    end_m=end_m, altitude_m=altitude_m, kinematics=kin, coach=coach,
                    crossings=crossings, background_level=level, welds=welds, gps=gps, tacho=tacho,
                    synthesis=synthesis, reverse_at_m=reverse_at)


def _read_crossings(top: _Section, route: Route, base_dir: Path, start_m: float, end_m: float,
                    synthesis: SynthesisSpec) -> tuple[CrossingSpec, ...]:
    out: list[CrossingSpec] = []
    lo, hi = min(start_m, end_m), max(start_m, end_m)
    for i, item in enumerate(top.items('crossings', [])):
        sec = _Section(item, f'crossings[{i}]')
        cid = sec.text('id')
        if not cid.strip():
            raise ScenarioError(f'{sec.key("id")}: must not be empty')
        if any(c.id == cid for c in out):
            raise ScenarioError(f'{sec.key("id")}: {cid!r} appears twice')
        max_off = sec.number('max_offset_m', 5.0, _positive, '> 0')
        if 'position_m' in sec.data:
            pos = sec.number('position_m')
            if 'lat' in sec.data or 'lon' in sec.data:
                raise ScenarioError(f'{sec.path}: give either position_m or lat/lon, not both')
        else:
            lat, lon = sec.number('lat'), sec.number('lon')
            pos, lateral = route.project(lat, lon)
            if lateral > max_off:
                raise ScenarioError(f'{sec.path}: crossing {cid!r} at ({lat}, {lon}) is {lateral:.1f} m off the '
                                    f'route (max_offset_m {max_off:g})')
        if not 0.0 <= pos <= route.length_m:
            raise ScenarioError(f'{sec.path}: crossing {cid!r} at {pos:g} m is off the route '
                                f'(length {route.length_m:.1f} m)')
        margin = synthesis.before_m + synthesis.after_m
        if not lo + margin <= pos <= hi - margin:
            raise ScenarioError(f'{sec.path}: crossing {cid!r} at {pos:g} m is not passed completely in this run '
                                f'(the run covers {lo:g}-{hi:g} m; keep {margin:g} m clear of its ends)')
        fe_file = sec.text('fe_file', '')
        fe_options = sec.raw('fe_options', {})
        if not isinstance(fe_options, dict):
            raise ScenarioError(f'{sec.key("fe_options")}: expected a mapping')
        if fe_file:
            if sec.data.get('state') is not None:
                raise ScenarioError(f'{sec.path}: give either state or fe_file, not both')
            fe_path = (base_dir / fe_file).resolve()
            if not fe_path.is_file():
                raise ScenarioError(f'{sec.key("fe_file")}: {fe_path} does not exist')
            state, fe_file = '', str(fe_path)
        else:
            state = sec.text('state', 'nominal')
            known = _known_states()
            if state not in known:
                raise ScenarioError(f'{sec.key("state")}: unknown crossing state {state!r}, '
                                    f'expected one of {list(known)}')
        out.append(CrossingSpec(id=cid, type=sec.text('type', '54E1-1:9'), position_m=pos,
                                nose_side=sec.text('nose_side', choices=SIDES),
                                orientation=sec.text('orientation', choices=ORIENTATIONS),
                                state=state, fe_file=fe_file, fe_options=dict(fe_options),
                                track=sec.text('track', '')))
        sec.done()
    out.sort(key=lambda c: c.position_m)
    margin = synthesis.before_m + synthesis.after_m
    for a, b in zip(out, out[1:]):
        if b.position_m - a.position_m < margin:
            raise ScenarioError(f'crossings: {a.id!r} at {a.position_m:g} m and {b.id!r} at {b.position_m:g} m '
                                f'are closer than their passage windows (synthesis before_m + after_m = '
                                f'{margin:g} m)')
    return tuple(out)
