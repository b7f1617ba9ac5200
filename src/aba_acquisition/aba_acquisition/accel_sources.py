"""Accelerometer sample sources behind one interface, ROS-free (thesis 4.2.1: axle-box
accelerometers sampled at 25.6 kHz).

A source yields successive (n_channels, n) float32 arrays in m/s^2:

* `SimulatedSource`: plain-track vibration (`TrackVibration`) at the speed of a
  `SpeedProfile`, deterministic for a seed;
* `FileSource`: multichannel WAV (scipy.io.wavfile), NPY or CSV, laid out (n_samples,
  n_channels); integer WAV PCM and all other values are multiplied by `scale`;
* `NidaqmxSource`: an NI-DAQmx IEPE module (NI 9234 family: 25.6 kS/s exactly) through NI's
  `nidaqmx` package, imported only when this source is built. It uses `Task`,
  `ai_channels.add_ai_accel_chan`, `timing.cfg_samp_clk_timing`, `timing.samp_clk_rate`,
  `stream_readers.AnalogMultiChannelReader.read_many_sample`, `start` and `close`.

`hardware_paced` says whether `read` blocks until the samples exist (a DAQ) or returns at
once (then the caller paces by the sample clock, see `SampleClock`).
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Sequence

import numpy as np

from .tacho import SpeedProfile
from .track_vibration import TrackVibration


class SampleSource:
    """Interface of every accelerometer source."""

    n_channels: int
    sample_rate_hz: float
    hardware_paced: bool = False

    def start(self) -> int:
        """Start acquiring; returns the wall-clock time of sample 0 [ns since epoch]."""
        return time.time_ns()

    def read(self, n_samples: int) -> np.ndarray:
        """Next (n_channels, <= n_samples) float32 [m/s^2]; 0 columns when exhausted."""
        raise NotImplementedError

    def skip(self, n_samples: int) -> None:
        """Drop `n_samples` (declared lost) so that sample indices stay aligned with the data."""
        self.read(n_samples)

    def close(self) -> None:
        """Release the hardware or file."""


class SimulatedSource(SampleSource):
    def __init__(self, n_channels: int, sample_rate_hz: float, seed: int, profile: SpeedProfile,
                 **vibration_options) -> None:
        self.n_channels = n_channels
        self.sample_rate_hz = float(sample_rate_hz)
        self.profile = profile
        self._vibration = TrackVibration(n_channels, sample_rate_hz, seed, **vibration_options)
        self._index = 0

    def skip(self, n_samples: int) -> None:
        self._index += n_samples      # no need to synthesize what nobody will see

    def read(self, n_samples: int) -> np.ndarray:
        self._index += n_samples
        speed = float(self.profile.speed(self._index / self.sample_rate_hz))
        return self._vibration.next_block(n_samples, speed)


def load_samples(path: str | Path, sample_rate_hz: float) -> np.ndarray:
    """(n_samples, n_channels) samples of a WAV, NPY or CSV file (memory-mapped for WAV/NPY).

    A WAV's own rate must equal `sample_rate_hz`; a CSV may have one header line."""
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.is_file():
        raise ValueError(f'sample file {str(path)!r} does not exist')
    if suffix == '.wav':
        from scipy.io import wavfile
        rate, data = wavfile.read(path, mmap=True)
        if abs(rate - sample_rate_hz) > 1e-6 * sample_rate_hz:
            raise ValueError(f'{path.name}: WAV sample rate {rate} Hz != sample_rate_hz {sample_rate_hz}')
    elif suffix == '.npy':
        data = np.load(path, mmap_mode='r')
    elif suffix == '.csv':
        with path.open() as f:
            first = f.readline()
        try:
            [float(v) for v in first.replace(';', ',').split(',')]
            skip = 0
        except ValueError:
            skip = 1
        data = np.loadtxt(path, delimiter=',', skiprows=skip, dtype=np.float64, ndmin=2)
    else:
        raise ValueError(f'{path.name}: unsupported sample file type {suffix!r} (use .wav, .npy, .csv)')
    data = data[:, None] if data.ndim == 1 else data
    if data.ndim != 2 or data.shape[0] == 0:
        raise ValueError(f'{path.name}: expected (n_samples, n_channels) data, got shape {data.shape}')
    return data


class FileSource(SampleSource):
    def __init__(self, path: str | Path, n_channels: int, sample_rate_hz: float, scale: float = 1.0,
                 loop: bool = False) -> None:
        self._data = load_samples(path, sample_rate_hz)
        self._scale = float(scale)
        if self._data.shape[1] != n_channels:
            raise ValueError(f'{Path(path).name}: {self._data.shape[1]} channels in the file but '
                             f'{n_channels} channel_names configured')
        self.n_channels = n_channels
        self.sample_rate_hz = float(sample_rate_hz)
        self.loop = loop
        self._pos = 0

    def read(self, n_samples: int) -> np.ndarray:
        parts, need = [], n_samples
        while need > 0:
            if self._pos >= self._data.shape[0]:
                if not self.loop:
                    break
                self._pos = 0
            chunk = self._data[self._pos:self._pos + need]
            self._pos += chunk.shape[0]
            need -= chunk.shape[0]
            parts.append(np.asarray(chunk, dtype=np.float64))
        if not parts:
            return np.zeros((self.n_channels, 0), dtype=np.float32)
        return (np.concatenate(parts).T * self._scale).astype(np.float32)


class NidaqmxSource(SampleSource):
    """NI-DAQmx IEPE accelerometers, continuous hardware-timed acquisition."""

    hardware_paced = True
    G_MPS2 = 9.80665

    def __init__(self, physical_channels: Sequence[str], sample_rate_hz: float,
                 ranges_mps2: Sequence[float], sensitivities_mv_per_g: Sequence[float],
                 excitation_current_a: float = 0.002, buffer_s: float = 10.0,
                 timeout_s: float = 2.0) -> None:
        if not (len(physical_channels) == len(ranges_mps2) == len(sensitivities_mv_per_g)):
            raise ValueError('daq_physical_channels, channel ranges and daq_sensitivities_mv_per_g '
                             'must have the same length')
        import nidaqmx  # only when this source is chosen
        from nidaqmx.constants import (AccelSensitivityUnits, AccelUnits, AcquisitionType,
                                       ExcitationSource)
        from nidaqmx.stream_readers import AnalogMultiChannelReader
        self.n_channels = len(physical_channels)
        self._timeout_s = timeout_s
        self._task = nidaqmx.Task()
        try:
            for name, rng, sens in zip(physical_channels, ranges_mps2, sensitivities_mv_per_g):
                self._task.ai_channels.add_ai_accel_chan(
                    name, min_val=-float(rng), max_val=float(rng),
                    units=AccelUnits.METERS_PER_SECOND_SQUARED, sensitivity=float(sens),
                    sensitivity_units=AccelSensitivityUnits.MILLIVOLTS_PER_G,
                    current_excit_source=ExcitationSource.INTERNAL,
                    current_excit_val=float(excitation_current_a))
            self._task.timing.cfg_samp_clk_timing(
                float(sample_rate_hz), sample_mode=AcquisitionType.CONTINUOUS,
                samps_per_chan=int(buffer_s * sample_rate_hz))
            actual = float(self._task.timing.samp_clk_rate)
            if abs(actual - sample_rate_hz) > 1e-6 * sample_rate_hz:
                raise ValueError(f'the DAQ coerced sample_rate_hz {sample_rate_hz} to {actual} Hz '
                                 '(NI 9234: 51.2 kS/s / n)')
            self.sample_rate_hz = actual
            self._reader = AnalogMultiChannelReader(self._task.in_stream)
        except Exception:
            self._task.close()
            raise

    def start(self) -> int:
        self._task.start()
        return time.time_ns()

    def read(self, n_samples: int) -> np.ndarray:
        buf = np.empty((self.n_channels, n_samples), dtype=np.float64)
        self._reader.read_many_sample(buf, number_of_samples_per_channel=n_samples,
                                      timeout=self._timeout_s)
        return buf.astype(np.float32)

    def close(self) -> None:
        self._task.close()


class SampleClock:
    """Paces software sources by the sample clock: block k is due when the wall clock reaches
    its end, start + (k + 1) * n / fs. Falling further behind than `max_backlog_s` (like a
    DAQ buffer overflowing) declares the blocks in between lost, so a gap is visible."""

    def __init__(self, start_ns: int, sample_rate_hz: float, block_samples: int,
                 max_backlog_s: float) -> None:
        self.start_ns = start_ns
        self.fs = sample_rate_hz
        self.n = block_samples
        self.max_backlog_ns = int(max_backlog_s * 1e9)

    def due_ns(self, first_sample_index: int) -> int:
        return self.start_ns + round((first_sample_index + self.n) * 1e9 / self.fs)

    def blocks_to_skip(self, first_sample_index: int, now_ns: int) -> int:
        """Blocks to drop so that the next one is within the backlog limit (0 normally)."""
        lag_ns = now_ns - self.due_ns(first_sample_index)
        if lag_ns <= self.max_backlog_ns:
            return 0
        return int(lag_ns * self.fs / 1e9) // self.n
