"""Route scenario files: parsing and validation (the commented reference is
`config/scenario_example.yaml`).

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

import copy
import math
from dataclasses import dataclass, field
from datetime import datetime, UTC
from pathlib import Path
from typing import Any, Callable, cast

import numpy as np
import yaml

from aba_acquisition.channels import AXES, SIDES, ChannelInfo

from .kinematics import ALONG, Kinematics, Motion
from .route import Route

DIRECTIONS = ('forward', 'reverse')          # along the route polyline: first -> last point, or back
ORIENTATIONS = ('facing', 'trailing')        # thesis 4.3.2
KMH = 1.0 / 3.6
#: slowest speed a scenario may give: a measurement run does not creep below walking pace, and
#: the simulated work (samples, synthesis) grows as 1 / speed
MIN_SPEED_MPS = 1.0 * KMH
#: longest simulated run: bounds the work of `crossing-sim route` and the bridge
MAX_RUN_DURATION_S = 24 * 3600.0
MIN_CORNER_RADIUS_M = 150.0                  # tighter than any running line (EN 13803: ~150 m in yards)
DEFAULT_CORNER_RADIUS_M = 500.0              # a main-line curve
_REQUIRED = object()


class ScenarioError(ValueError):
    """A scenario file that cannot be run; the message names the key."""


@dataclass(frozen=True)
class CrossingSpec:
    id: str
    type: str
    position_m: float            # nose tip, along the route from its first point [m]
    nose_side: str               # rail of the nose looking from the closure rail to the nose tip
    orientation: str             # facing | trailing in this run (thesis 4.3.2)
    state: str                   # synthesis state (nominal/type1/type2/repaired), '' with fe_file
    fe_file: str = ''            # external FE output instead of the built-in model (absolute path)
    fe_options: dict = field(default_factory=dict)
    track: str = ''


@dataclass(frozen=True)
class Coach:
    channels: tuple[ChannelInfo, ...]
    front_leading: bool          # the coach's front (axle 1 side) leads in the running direction
    wheel_diameter_m: float      # nominal diameter the tachometer uses [m]
    wheel_diameter_error: float  # relative: true diameter = nominal * (1 + error)
    rear_wheel_gain: float       # thesis 4.3.3: leading wheel 30-35 % larger amplitude
    longitudinal_gain: float     # thesis 4.3.4: LABA 58-76 % smaller than VABA


@dataclass(frozen=True)
class GpsSpec:
    rate_hz: float
    sigma_m: float               # 1-sigma horizontal error per axis [m]
    correlation_s: float         # Gauss-Markov correlation time of the error, 0 = white [s]
    velocity_sigma_mps: float
    outages: tuple[tuple[float, float], ...]   # (start_s, duration_s) since the run start
    jumps: tuple[tuple[float, float, float, float], ...] = ()   # (start_s, duration_s, east_m, north_m)


@dataclass(frozen=True)
class TachoSpec:
    rate_hz: float
    pulses_per_revolution: int


@dataclass(frozen=True)
class WeldSpec:
    spacing_m: float             # plain-track weld spacing per rail, 0 = none [m]
    jitter_m: float              # uniform +- jitter of each weld position [m]
    amplitude_mps2: float        # peak ABA of an average weld at ref_speed_mps [m/s^2]
    ref_speed_mps: float
    beside_crossings_m: tuple[float, ...]   # welds on the nose rail at these offsets from the nose tip
    clear_of_crossings_m: float  # no plain-track weld closer than this to a nose tip [m]
    bands_hz: tuple[tuple[float, float], ...]   # frequency ranges the weld modes are drawn from


@dataclass(frozen=True)
class SynthesisSpec:
    before_m: float              # passage window before the nose tip [m]
    after_m: float               # and after it [m]
    speed_step_mps: float        # passages synthesized at speeds rounded to this step [m/s]
    gain_sigma: float            # passage-to-passage amplitude scatter (thesis 4.3.1 repeatability)


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str
    seed: int
    start_time_ns: int
    sample_rate_hz: float
    block_samples: int
    route: Route
    direction: str               # forward | reverse along the polyline
    start_m: float               # GPS antenna position on the route at t = 0 [m]
    end_m: float                 # the run ends when the antenna reaches it [m] (start_m after a reversal)
    altitude_m: float
    kinematics: Motion           # travelled distance p(t) >= 0 (never decreasing) with its stops
    coach: Coach
    crossings: tuple[CrossingSpec, ...]
    background_level: float      # factor on the plain-track vibration (0 = silent)
    welds: WeldSpec
    gps: GpsSpec
    tacho: TachoSpec
    synthesis: SynthesisSpec
    reverse_at_m: float | None = None   # route distance where the coach reverses back to start_m

    @property
    def sign(self) -> int:
        """+1 when the run (its first leg) goes towards increasing route distance."""
        return 1 if self.direction == 'forward' else -1

    @property
    def reverse_p_m(self) -> float:
        """Travelled distance at the reversal (inf without one)."""
        return math.inf if self.reverse_at_m is None else abs(self.reverse_at_m - self.start_m)

    @property
    def run_length_m(self) -> float:
        if self.reverse_at_m is not None:
            return 2.0 * self.reverse_p_m
        return abs(self.end_m - self.start_m)

    @property
    def span_m(self) -> tuple[float, float]:
        """(lowest, highest) route distance the antenna covers."""
        far = self.end_m if self.reverse_at_m is None else self.reverse_at_m
        return min(self.start_m, far), max(self.start_m, far)

    @property
    def legs(self) -> tuple[tuple[float, float, float, int], ...]:
        """(p_start, p_end, s_start, route_sign) of each leg: one, or two with a reversal."""
        if self.reverse_at_m is None:
            return ((0.0, self.run_length_m, self.start_m, self.sign),)
        r = self.reverse_p_m
        return ((0.0, r, self.start_m, self.sign), (r, 2 * r, self.reverse_at_m, -self.sign))

    def route_s(self, p_m):
        """Antenna route distance after travelling `p_m` (out to the reversal point and back)."""
        p = np.asarray(p_m, dtype=np.float64)
        r = self.reverse_p_m
        return self.start_m + self.sign * np.where(p <= r, p, 2 * r - p)

    def route_sign_at(self, p_m):
        """+1 while the coach runs towards increasing route distance, -1 otherwise."""
        p = np.asarray(p_m, dtype=np.float64)
        return np.where(p <= self.reverse_p_m, self.sign, -self.sign)

    @property
    def duration_s(self) -> float:
        return float(self.kinematics.time_at(self.run_length_m))


# ----------------------------------------------------------------------------- reading helpers

class _Section:
    """One mapping of the YAML with its key path; tracks used keys to reject unknown ones."""

    def __init__(self, data: Any, path: str) -> None:
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ScenarioError(f'{path or "scenario"}: expected a mapping, got {type(data).__name__}')
        self._used: set[str] = set()
        self.data, self.path = data, path

    def key(self, name: str) -> str:
        return f'{self.path}.{name}' if self.path else name

    def raw(self, name: str, default: Any = _REQUIRED) -> Any:
        self._used.add(name)
        if name not in self.data or self.data[name] is None:
            if default is _REQUIRED:
                raise ScenarioError(f'{self.key(name)}: required')
            return default
        return self.data[name]

    def number(self, name: str, default: Any = _REQUIRED, check: Callable[[float], bool] | None = None,
               check_text: str = '') -> float:
        v = self.raw(name, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ScenarioError(f'{self.key(name)}: expected a number, got {v!r}')
        if check is not None and not check(float(v)):
            raise ScenarioError(f'{self.key(name)}: {v!r} is invalid, must be {check_text}')
        return float(v)

    def integer(self, name: str, default: Any = _REQUIRED, minimum: int | None = None) -> int:
        v = self.raw(name, default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise ScenarioError(f'{self.key(name)}: expected an integer, got {v!r}')
        if minimum is not None and v < minimum:
            raise ScenarioError(f'{self.key(name)}: {v} is invalid, must be >= {minimum}')
        return v

    def text(self, name: str, default: Any = _REQUIRED, choices: tuple[str, ...] | None = None) -> str:
        v = self.raw(name, default)
        if not isinstance(v, str):
            raise ScenarioError(f'{self.key(name)}: expected text, got {v!r}')
        if choices is not None and v not in choices:
            raise ScenarioError(f'{self.key(name)}: {v!r} is not one of {list(choices)}')
        return v

    def flag(self, name: str, default: Any = _REQUIRED) -> bool:
        v = self.raw(name, default)
        if not isinstance(v, bool):
            raise ScenarioError(f'{self.key(name)}: expected true/false, got {v!r}')
        return v

    def items(self, name: str, default: Any = _REQUIRED) -> list:
        v = self.raw(name, default)
        if not isinstance(v, list):
            raise ScenarioError(f'{self.key(name)}: expected a list, got {v!r}')
        return v

    def section(self, name: str) -> _Section:
        return _Section(self.raw(name, {}), self.key(name))

    def done(self) -> None:
        unknown = sorted(set(self.data) - self._used)
        if unknown:
            raise ScenarioError(f'{self.path or "scenario"}: unknown key(s) {unknown}')


def _positive(v: float) -> bool:
    return v > 0


def _non_negative(v: float) -> bool:
    return v >= 0


def _pair_list(values: list, key: str, n: int = 2) -> list[tuple[float, ...]]:
    out = []
    for i, item in enumerate(values):
        if (not isinstance(item, (list, tuple)) or len(item) != n
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in item)):
            raise ScenarioError(f'{key}[{i}]: expected [{", ".join(["number"] * n)}], got {item!r}')
        out.append(tuple(float(x) for x in item))
    return out


def _merge(base: Any, over: Any) -> Any:
    """Deep merge: mappings key by key, `crossings` lists by id, everything else replaced."""
    if isinstance(base, dict) and isinstance(over, dict):
        out = dict(base)
        for k, v in over.items():
            if k == 'crossings' and isinstance(base.get(k), list) and isinstance(v, list):
                merged = [copy.deepcopy(c) for c in base[k]]
                index = {c.get('id'): i for i, c in enumerate(merged) if isinstance(c, dict)}
                for c in v:
                    if isinstance(c, dict) and c.get('id') in index:
                        merged[index[c['id']]] = _merge(merged[index[c['id']]], c)
                    else:
                        merged.append(c)
                out[k] = merged
            else:
                out[k] = _merge(base.get(k), v) if k in base else v
        return out
    return copy.deepcopy(over)


def _read_yaml(path: Path, seen: tuple[Path, ...] = ()) -> dict:
    path = path.resolve()
    if path in seen:
        raise ScenarioError(f'{path}: "base" chain loops back to itself')
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise FileNotFoundError(f'cannot read scenario {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{path}: not valid YAML: {exc}') from None
    if not isinstance(data, dict):
        raise ScenarioError(f'{path}: a scenario must be a YAML mapping')
    base = data.pop('base', None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ScenarioError(f'{path}: base: expected a file name, got {base!r}')
    return _merge(_read_yaml(path.parent / base, seen + (path,)), data)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file (FE file paths are relative to it)."""
    path = Path(path)
    data = _read_yaml(path)
    try:
        return scenario_from_dict(data, base_dir=path.resolve().parent, source=str(path))
    except ScenarioError as exc:
        raise ScenarioError(f'{path}: {exc}') from None


def _start_time_ns(value: Any, key: str) -> int:
    if isinstance(value, datetime):
        dt = value
    elif isinstance(value, str):
        try:
            dt = datetime.fromisoformat(value.replace('Z', '+00:00'))
        except ValueError:
            raise ScenarioError(f'{key}: {value!r} is not an ISO 8601 time such as 2026-03-01T10:00:00Z') from None
    else:
        raise ScenarioError(f'{key}: expected an ISO 8601 time, got {value!r}')
    if dt.tzinfo is None:
        dt = dt.replace(tzinfo=UTC)
    return int(round(dt.timestamp() * 1e6)) * 1000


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
        dwell = st.number('dwell_s', check=_non_negative, check_text='>= 0')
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
    for i, (s, d) in enumerate(outages):
        if s < 0 or d <= 0:
            raise ScenarioError(f'{gsec.key("outages")}[{i}]: need start_s >= 0 and duration_s > 0')
    jumps = _pair_list(gsec.items('jumps', []), gsec.key('jumps'), n=4)
    for i, (s, d, _, _) in enumerate(jumps):
        if s < 0 or d <= 0:
            raise ScenarioError(f'{gsec.key("jumps")}[{i}]: need start_s >= 0 and duration_s > 0')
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
    return tuple(out)
