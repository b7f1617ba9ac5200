"""Tacho pulse sources: simulated, gpiod (fake of the libgpiod v2 bindings), nidaqmx counter (fake)."""
import time

import pytest

from aba_acquisition.tacho import (DIRECTION_FORWARD, DIRECTION_REVERSE, DIRECTION_UNKNOWN, Odometer,
                                   SpeedProfile, distance_per_pulse_m)
from aba_acquisition.tacho_sources import SimulatedPulseSource
from fake_packages import import_fake_package, install_fake_package
from test_accel_sources import fake_nidaqmx  # noqa: F401  (fixture)

DPP = distance_per_pulse_m(0.92, 100)

# A fake of the part of the libgpiod v2 Python bindings the gpiod source uses. Events come from
# FAKE_EVENTS (tests in this process) or, with FAKE_GPIOD_PULSE_HZ set, from a quadrature pulse
# train in real time (phase B lagging A by 90 degrees forward, leading when FAKE_GPIOD_DIRECTION=-1).
FAKE_GPIOD = {
    'gpiod/__init__.py': '''
        import enum, os, time
        from . import line

        FAKE_EVENTS = []        # (line_offset, rising, timestamp_ns) queued by tests
        REQUESTS = []

        class LineSettings:
            def __init__(self, direction=None, edge_detection=None, bias=None, event_clock=None,
                         debounce_period=None):
                self.edge_detection, self.bias, self.event_clock = edge_detection, bias, event_clock

        class EdgeEvent:
            class Type(enum.Enum):
                RISING_EDGE = 1
                FALLING_EDGE = 2
            def __init__(self, event_type, line_offset, timestamp_ns):
                self.event_type, self.line_offset, self.timestamp_ns = event_type, line_offset, timestamp_ns

        class LineRequest:
            def __init__(self, path, consumer, config):
                (self.offsets, self.settings), = config.items()
                self.path, self.consumer, self.released = path, consumer, False
                self.t0 = time.time_ns()
                self.hz = float(os.environ.get('FAKE_GPIOD_PULSE_HZ', '0'))
                self.sign = int(os.environ.get('FAKE_GPIOD_DIRECTION', '1'))
                self.edges_done = 0
            def _generated(self):
                if not self.hz:
                    return []
                quarter = 1e9 / self.hz / 4
                due = int((time.time_ns() - self.t0) / quarter)
                out = []
                a, b = self.offsets[0], self.offsets[-1]
                order = [(a, True), (b, True), (a, False), (b, False)] if self.sign > 0 else \\
                        [(b, True), (a, True), (b, False), (a, False)]
                for k in range(self.edges_done, due):
                    off, rising = order[k % 4]
                    if len(self.offsets) == 1 and off != a:
                        continue
                    out.append((off, rising, int(self.t0 + (k + 1) * quarter)))
                self.edges_done = max(self.edges_done, due)
                return out
            def wait_edge_events(self, timeout=None):
                FAKE_EVENTS.extend(self._generated())
                return bool(FAKE_EVENTS)
            def read_edge_events(self, max_events=None):
                events = [EdgeEvent(EdgeEvent.Type.RISING_EDGE if r else EdgeEvent.Type.FALLING_EDGE, o, t)
                          for o, r, t in FAKE_EVENTS[:16]]
                del FAKE_EVENTS[:16]
                return events
            def get_value(self, offset):
                return line.Value.INACTIVE
            def release(self):
                self.released = True

        def request_lines(path, consumer=None, config=None):
            req = LineRequest(path, consumer, config)
            REQUESTS.append(req)
            return req
    ''',
    'gpiod/line.py': '''
        import enum
        class Edge(enum.Enum):
            NONE = 1
            RISING = 2
            FALLING = 3
            BOTH = 4
        class Bias(enum.Enum):
            AS_IS = 1
            UNKNOWN = 2
            DISABLED = 3
            PULL_UP = 4
            PULL_DOWN = 5
        class Clock(enum.Enum):
            MONOTONIC = 1
            REALTIME = 2
            HTE = 3
        class Value(enum.Enum):
            INACTIVE = 0
            ACTIVE = 1
    ''',
}


def install_fake_gpiod(directory):
    return install_fake_package(directory, FAKE_GPIOD)


@pytest.fixture
def fake_gpiod(tmp_path, monkeypatch):
    yield from import_fake_package('gpiod', FAKE_GPIOD, tmp_path, monkeypatch)


def test_simulated_source_gives_the_profile_distance():
    profile = SpeedProfile([0.0, 0.2], [50.0, 50.0])
    src = SimulatedPulseSource(profile, DPP, DIRECTION_FORWARD)
    src.start()
    odo = Odometer(100, 0.92)
    t_end = time.monotonic() + 0.3
    while time.monotonic() < t_end:
        for t, d in src.poll():
            odo.add_pulse(t, d)
        time.sleep(0.01)
    elapsed = (time.time_ns() - src._t0_ns) / 1e9
    assert odo.distance_m == pytest.approx(50.0 * elapsed, abs=50.0 * 0.02 + DPP)
    assert odo.speed_mps(odo.last_pulse_ns) == pytest.approx(50.0, rel=1e-3)
    assert odo.direction == DIRECTION_FORWARD


def test_gpiod_single_phase_counts_rising_edges(fake_gpiod):
    from aba_acquisition.tacho_sources import GpiodPulseSource
    src = GpiodPulseSource('/dev/gpiochip0', 17, -1, 'pull_up', DIRECTION_UNKNOWN)
    req = fake_gpiod.REQUESTS[-1]
    assert req.offsets == (17,) and req.settings.edge_detection == fake_gpiod.line.Edge.RISING
    assert req.settings.event_clock == fake_gpiod.line.Clock.REALTIME
    assert req.settings.bias == fake_gpiod.line.Bias.PULL_UP
    fake_gpiod.FAKE_EVENTS.extend([(17, True, 100), (17, False, 150), (17, True, 200)] * 10)
    pulses = src.poll()
    assert [p[0] for p in pulses] == [100, 200] * 10 and {p[1] for p in pulses} == {DIRECTION_UNKNOWN}
    assert not src.two_phase
    src.close()
    assert req.released


@pytest.mark.parametrize('order,direction', [
    ([(17, True), (18, True), (17, False), (18, False)], DIRECTION_FORWARD),
    ([(18, True), (17, True), (18, False), (17, False)], DIRECTION_REVERSE)])
def test_gpiod_quadrature_gives_direction(fake_gpiod, order, direction):
    from aba_acquisition.tacho_sources import GpiodPulseSource
    src = GpiodPulseSource('/dev/gpiochip1', 17, 18, 'disabled')
    req = fake_gpiod.REQUESTS[-1]
    assert req.offsets == (17, 18) and req.settings.edge_detection == fake_gpiod.line.Edge.BOTH
    fake_gpiod.FAKE_EVENTS.extend((o, r, 1000 * k) for k, (o, r) in enumerate(order * 5))
    pulses = src.poll()
    assert len(pulses) == 5 and all(d == direction for _, d in pulses)
    assert src.two_phase


@pytest.mark.parametrize('two_phase,sign,expected', [(False, 1, DIRECTION_UNKNOWN), (True, 1, DIRECTION_FORWARD),
                                                     (True, -1, DIRECTION_REVERSE)])
def test_nidaqmx_counter(fake_nidaqmx, monkeypatch, two_phase, sign, expected):  # noqa: F811 -- pytest injects the imported fixture
    from aba_acquisition.tacho_sources import NidaqmxCounterSource
    monkeypatch.setenv('FAKE_NIDAQMX_PULSE_HZ', '2000')
    monkeypatch.setenv('FAKE_NIDAQMX_DIRECTION', str(sign))
    src = NidaqmxCounterSource('cDAQ1Mod3/ctr0', two_phase, 100, DIRECTION_UNKNOWN)
    call = fake_nidaqmx.CALLS[-1]
    c = fake_nidaqmx.constants
    if two_phase:
        assert call[0] == 'add_ci_ang_encoder_chan' and call[2]['decoding_type'] == c.EncoderType.X_1
        assert call[2]['units'] == c.AngleUnits.TICKS and call[2]['pulses_per_rev'] == 100
    else:
        assert call[0] == 'add_ci_count_edges_chan' and call[2]['edge'] == c.Edge.RISING
    src.start()
    time.sleep(0.1)
    t_before = time.time_ns()
    pulses = src.poll()
    assert 100 <= len(pulses) <= 600 and all(d == expected for _, d in pulses)
    times = [t for t, _ in pulses]
    assert times == sorted(times) and times[-1] <= time.time_ns() and times[-1] >= t_before
    src.close()
