"""The data model of a route scenario (what `scenario.load_scenario` returns): the run, the
coach, the crossings and their states, the GPS, tacho, weld and synthesis settings (thesis 4.2.1:
axle-box accelerometers at 25.6 kHz, a roof GPS antenna, a tachometer; thesis 4.3.2 for the
facing/trailing orientation)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aba_acquisition.channels import ChannelInfo

from .kinematics import Motion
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
