"""Accelerometer sources (simulated, file, nidaqmx against a fake driver) and the sample clock."""

import numpy as np
import pytest
from scipy.io import wavfile

from aba_acquisition.accel_sources import FileSource, SampleClock, SimulatedSource, load_samples
from aba_acquisition.tacho import SpeedProfile
from fake_packages import import_fake_package, install_fake_package

FS = 25600.0

# A fake of the small part of NI's `nidaqmx` package the sources use (no card here). Written to
# a directory put first on sys.path / PYTHONPATH, so the code under test imports it as the driver.
FAKE_NIDAQMX = {
    'nidaqmx/__init__.py': '''
        """Fake nidaqmx: Task with AI accel channels (sine per channel at the sample clock pace)
        and CI channels (pulses at FAKE_NIDAQMX_PULSE_HZ, signed by FAKE_NIDAQMX_DIRECTION)."""
        import os, time
        from . import constants, stream_readers

        class DaqError(Exception):
            def __init__(self, message, error_code):
                super().__init__(message)
                self.error_code = error_code

        CALLS = []          # (name, args, kwargs) of every configuration call, for the tests

        class _Channels:
            def __init__(self, task):
                self._task = task
            def add_ai_accel_chan(self, physical_channel, **kw):
                CALLS.append(('add_ai_accel_chan', physical_channel, kw))
                self._task.ai.append((physical_channel, kw))
            def add_ci_count_edges_chan(self, counter, **kw):
                CALLS.append(('add_ci_count_edges_chan', counter, kw))
                self._task.ci.append((counter, kw))
            def add_ci_ang_encoder_chan(self, counter, **kw):
                CALLS.append(('add_ci_ang_encoder_chan', counter, kw))
                self._task.ci.append((counter, kw))

        class _Timing:
            samp_clk_rate = 0.0
            def cfg_samp_clk_timing(self, rate, sample_mode=None, samps_per_chan=1000):
                CALLS.append(('cfg_samp_clk_timing', rate, dict(sample_mode=sample_mode,
                                                                samps_per_chan=samps_per_chan)))
                # NI 9234: 51.2 kS/s / n, coerced to the next rate at or above the request
                self.samp_clk_rate = min(51200.0 / n for n in range(1, 32) if 51200.0 / n >= rate - 1e-9) \\
                    if rate <= 51200.0 else 51200.0

        class Task:
            def __init__(self):
                self.ai, self.ci = [], []
                self.ai_channels = self.ci_channels = _Channels(self)
                self.timing = _Timing()
                self.in_stream = self
                self.started_ns = None
                self.reads = 0
                self.closed = False
            def start(self):
                self.started_ns = time.monotonic_ns()
            def read(self):
                if self.started_ns is None:
                    raise DaqError('task not started', -200473)
                elapsed = (time.monotonic_ns() - self.started_ns) / 1e9
                count = int(elapsed * float(os.environ.get('FAKE_NIDAQMX_PULSE_HZ', '1000')))
                return float(count * int(os.environ.get('FAKE_NIDAQMX_DIRECTION', '1')))
            def close(self):
                self.closed = True
    ''',
    'nidaqmx/constants.py': '''
        import enum
        class AccelUnits(enum.Enum):
            G = 10186
            METERS_PER_SECOND_SQUARED = 12470
        class AccelSensitivityUnits(enum.Enum):
            MILLIVOLTS_PER_G = 12509
            VOLTS_PER_G = 12510
        class ExcitationSource(enum.Enum):
            INTERNAL = 10200
            EXTERNAL = 10167
            NONE = 10230
        class AcquisitionType(enum.Enum):
            FINITE = 10178
            CONTINUOUS = 10123
        class Edge(enum.Enum):
            RISING = 10280
            FALLING = 10171
        class CountDirection(enum.Enum):
            COUNT_UP = 10128
            COUNT_DOWN = 10124
        class EncoderType(enum.Enum):
            X_1 = 10090
            X_2 = 10091
            X_4 = 10092
        class AngleUnits(enum.Enum):
            DEGREES = 10146
            TICKS = 10304
    ''',
    'nidaqmx/stream_readers.py': '''
        import os, time
        import numpy as np

        class AnalogMultiChannelReader:
            """Blocks until the samples exist at the task's sample clock; channel k is a
            (k + 1) m/s^2 sine at 100 Hz of the sample index. FAKE_NIDAQMX_FAIL_READ=k makes the
            k-th read raise a buffer overflow once per process."""
            failed = False
            def __init__(self, in_stream):
                self._task = in_stream
                self._index = 0
            def read_many_sample(self, data, number_of_samples_per_channel, timeout=10.0):
                from . import DaqError
                task = self._task
                fs = task.timing.samp_clk_rate
                if task.started_ns is None:
                    raise DaqError('task not started', -200473)
                task.reads += 1
                fail_at = int(os.environ.get('FAKE_NIDAQMX_FAIL_READ', '0'))
                if fail_at and task.reads == fail_at and not AnalogMultiChannelReader.failed:
                    AnalogMultiChannelReader.failed = True
                    raise DaqError('buffer overflow', -200279)
                n = number_of_samples_per_channel
                due_ns = task.started_ns + (self._index + n) * 1e9 / fs
                wait = (due_ns - time.monotonic_ns()) / 1e9
                if wait > timeout:
                    raise DaqError('timeout', -200284)
                if wait > 0:
                    time.sleep(wait)
                idx = self._index + np.arange(n)
                for k in range(data.shape[0]):
                    data[k, :] = (k + 1) * np.sin(2 * np.pi * 100.0 * idx / fs)
                self._index += n
                return n
    ''',
}


def install_fake_nidaqmx(directory):
    return install_fake_package(directory, FAKE_NIDAQMX)


@pytest.fixture
def fake_nidaqmx(tmp_path, monkeypatch):
    yield from import_fake_package('nidaqmx', FAKE_NIDAQMX, tmp_path, monkeypatch)


# -- simulated -------------------------------------------------------------------------------
def test_simulated_source_follows_its_speed_profile():
    profile = SpeedProfile([0.0, 1.0, 2.0], [0.0, 0.0, 30.0])
    src = SimulatedSource(2, FS, 5, profile)
    still = src.read(int(FS))
    moving = np.hstack([src.read(1280) for _ in range(20)])
    assert still.shape == (2, int(FS)) and still.dtype == np.float32
    assert np.sqrt(np.mean(still ** 2)) < 0.2 < 2.0 < np.sqrt(np.mean(moving[:, -5000:] ** 2))
    a = SimulatedSource(2, FS, 5, profile)
    a.skip(int(FS))
    assert a._index == int(FS)


# -- file ------------------------------------------------------------------------------------
def ramp(n, c):
    return (np.arange(n * c, dtype=np.float64).reshape(n, c) / 100.0)


def drain(src, block):
    parts = []
    while True:
        x = src.read(block)
        if x.shape[1] == 0:
            return np.hstack(parts) if parts else x
        parts.append(x)


def test_float_wav_round_trip(tmp_path):
    data = ramp(3000, 3).astype(np.float32)
    wavfile.write(tmp_path / 'a.wav', int(FS), data)
    src = FileSource(tmp_path / 'a.wav', 3, FS)
    out = drain(src, 1280)
    np.testing.assert_allclose(out, data.T, rtol=1e-6)
    assert src.read(10).shape == (3, 0)


def test_int16_wav_is_scaled(tmp_path):
    data = (np.arange(2000).reshape(1000, 2) - 1000).astype(np.int16)
    wavfile.write(tmp_path / 'b.wav', int(FS), data)
    out = drain(FileSource(tmp_path / 'b.wav', 2, FS, scale=0.01), 300)
    np.testing.assert_allclose(out, data.T * 0.01, rtol=1e-6)


def test_npy_and_csv_with_header_and_loop(tmp_path):
    data = ramp(500, 2)
    np.save(tmp_path / 'c.npy', data)
    np.testing.assert_allclose(drain(FileSource(tmp_path / 'c.npy', 2, FS), 128), data.T, rtol=1e-6)
    (tmp_path / 'd.csv').write_text('a1_left_z,a1_right_z\n' + '\n'.join(f'{a},{b}' for a, b in data))
    np.testing.assert_allclose(drain(FileSource(tmp_path / 'd.csv', 2, FS), 128), data.T, rtol=1e-6)
    looped = FileSource(tmp_path / 'c.npy', 2, FS, loop=True)
    out = np.hstack([looped.read(300) for _ in range(4)])
    np.testing.assert_allclose(out, np.vstack([data] * 3)[:1200].T, rtol=1e-6)
    one = tmp_path / 'e.csv'
    one.write_text('\n'.join(str(v) for v in data[:, 0]))
    assert load_samples(one, FS).shape == (500, 1)


def test_file_errors_are_clear(tmp_path):
    wavfile.write(tmp_path / 'r.wav', 48000, np.zeros((10, 2), np.float32))
    with pytest.raises(ValueError, match='sample rate'):
        FileSource(tmp_path / 'r.wav', 2, FS)
    np.save(tmp_path / 'x.npy', np.zeros((10, 3)))
    with pytest.raises(ValueError, match='3 channels in the file'):
        FileSource(tmp_path / 'x.npy', 2, FS)
    with pytest.raises(ValueError, match='does not exist'):
        FileSource(tmp_path / 'none.npy', 2, FS)
    (tmp_path / 'y.txt').write_text('1,2')
    with pytest.raises(ValueError, match='unsupported'):
        FileSource(tmp_path / 'y.txt', 2, FS)


# -- nidaqmx ---------------------------------------------------------------------------------
def test_nidaqmx_source_configures_iepe_channels_and_reads_at_pace(fake_nidaqmx):
    from aba_acquisition.accel_sources import NidaqmxSource
    src = NidaqmxSource(['cDAQ1Mod1/ai0', 'cDAQ1Mod1/ai1'], FS, [500.0, 250.0], [10.0, 100.0],
                        excitation_current_a=0.002, buffer_s=5.0)
    calls = [c for c in fake_nidaqmx.CALLS if c[0] == 'add_ai_accel_chan']
    assert [c[1] for c in calls] == ['cDAQ1Mod1/ai0', 'cDAQ1Mod1/ai1']
    kw = calls[1][2]
    c = fake_nidaqmx.constants
    assert kw['min_val'] == -250.0 and kw['max_val'] == 250.0 and kw['sensitivity'] == 100.0
    assert kw['units'] == c.AccelUnits.METERS_PER_SECOND_SQUARED
    assert kw['sensitivity_units'] == c.AccelSensitivityUnits.MILLIVOLTS_PER_G
    assert kw['current_excit_source'] == c.ExcitationSource.INTERNAL and kw['current_excit_val'] == 0.002
    timing = [c for c in fake_nidaqmx.CALLS if c[0] == 'cfg_samp_clk_timing'][0]
    assert timing[1] == FS and timing[2]['sample_mode'] == c.AcquisitionType.CONTINUOUS
    assert timing[2]['samps_per_chan'] == int(5.0 * FS)
    assert src.hardware_paced and src.sample_rate_hz == FS
    src.start()
    x = np.hstack([src.read(1280) for _ in range(3)])
    idx = np.arange(3 * 1280)
    np.testing.assert_allclose(x[1], 2 * np.sin(2 * np.pi * 100 * idx / FS), atol=1e-5)
    src.close()
    assert src._task.closed


def test_nidaqmx_coerced_rate_is_an_error(fake_nidaqmx):
    from aba_acquisition.accel_sources import NidaqmxSource
    with pytest.raises(ValueError, match='coerced'):
        NidaqmxSource(['a/ai0'], 20000.0, [500.0], [10.0])


def test_nidaqmx_list_lengths_must_agree(fake_nidaqmx):
    from aba_acquisition.accel_sources import NidaqmxSource
    with pytest.raises(ValueError, match='same length'):
        NidaqmxSource(['a/ai0', 'a/ai1'], FS, [500.0], [10.0])


# -- sample clock ----------------------------------------------------------------------------
def test_sample_clock_due_times_and_loss():
    clock = SampleClock(start_ns=1_000_000_000, sample_rate_hz=FS, block_samples=1280, max_backlog_s=2.0)
    assert clock.due_ns(0) == 1_000_000_000 + 50_000_000
    assert clock.due_ns(1280 * 10) == 1_000_000_000 + 11 * 50_000_000
    assert clock.blocks_to_skip(0, clock.due_ns(0) + 1_999_000_000) == 0
    skip = clock.blocks_to_skip(0, clock.due_ns(0) + 3_000_000_000)
    assert skip == 60
