"""Channel metadata and multi-channel sample blocks, ROS-free (thesis 4.2.1: 25.6 kHz ABA).

`Block` is the in-memory form of `aba_msgs/AbaBlock` used by every core module; `msg_conv`
translates it to and from the message.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

SIDES = ('left', 'right')
AXES = ('vertical', 'longitudinal')


@dataclass(frozen=True)
class ChannelInfo:
    """One accelerometer channel: where it sits on the bogie and its range."""

    name: str
    unit: str = 'm/s^2'
    axle: int = 1                    # 1 = front axle in the coach's forward direction
    side: str = 'left'               # seen in the coach's forward direction
    axis: str = 'vertical'
    offset_from_gps_m: float = 0.0   # positive towards the coach's front [m]
    range_mps2: float = 500.0        # full scale; |a| >= range is clipping [m/s^2]

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError('channel name must not be empty')
        if self.side not in SIDES:
            raise ValueError(f'channel {self.name!r}: side must be one of {SIDES}, got {self.side!r}')
        if self.axis not in AXES:
            raise ValueError(f'channel {self.name!r}: axis must be one of {AXES}, got {self.axis!r}')
        if self.axle < 1:
            raise ValueError(f'channel {self.name!r}: axle must be >= 1, got {self.axle}')
        if not np.isfinite(self.offset_from_gps_m):
            raise ValueError(f'channel {self.name!r}: offset_from_gps_m must be finite')
        if not self.range_mps2 > 0:
            raise ValueError(f'channel {self.name!r}: range_mps2 must be > 0, got {self.range_mps2}')


def channels_from_lists(names: Sequence[str], axles: Sequence[int], sides: Sequence[str],
                        axes: Sequence[str], offsets_from_gps_m: Sequence[float],
                        ranges_mps2: Sequence[float]) -> tuple[ChannelInfo, ...]:
    """Build channels from parallel lists (the form ROS parameters take); lengths must agree."""
    lists = {'channel_axles': axles, 'channel_sides': sides, 'channel_axes': axes,
             'channel_offsets_from_gps_m': offsets_from_gps_m, 'channel_ranges_mps2': ranges_mps2}
    for key, values in lists.items():
        if len(values) != len(names):
            raise ValueError(f'{key} has {len(values)} entries but channel_names has {len(names)}')
    if len(set(names)) != len(names):
        raise ValueError(f'channel names must be unique: {list(names)}')
    return tuple(ChannelInfo(name=n, axle=int(a), side=s, axis=x, offset_from_gps_m=float(o),
                             range_mps2=float(r))
                 for n, a, s, x, o, r in zip(names, axles, sides, axes, offsets_from_gps_m, ranges_mps2))


class SamplesUnavailable(ValueError):
    """A block whose header is known but whose samples cannot be read any more (e.g. its bag chunk
    fails to decode when a window first needs it): a consumer counts its samples as missing."""


@dataclass
class Block:
    """All channels over one block of samples; `data` is (n_channels, n_samples) float32 in m/s^2."""

    sequence: int
    first_sample_index: int
    sample_rate_hz: float
    stamp_ns: int                       # acquisition time of the first sample [ns since epoch]
    channels: tuple[ChannelInfo, ...]
    data: np.ndarray
    clipped: np.ndarray = field(default=None)  # type: ignore[arg-type]  # (n_channels,) bool; None: computed from ranges in __post_init__

    def __post_init__(self) -> None:
        self.data = np.asarray(self.data, dtype=np.float32)
        if self.data.ndim != 2 or self.data.shape[0] != len(self.channels):
            raise ValueError(f'block data must be (n_channels={len(self.channels)}, n_samples), '
                             f'got {self.data.shape}')
        if self.clipped is None:
            self.clipped = clipping_flags(self.data, self.channels)
        self.clipped = np.asarray(self.clipped, dtype=bool)

    @property
    def n_samples(self) -> int:
        return int(self.data.shape[1])

    @property
    def end_sample_index(self) -> int:
        """Index one past the last sample of this block."""
        return self.first_sample_index + self.n_samples


def clipping_flags(data: np.ndarray, channels: Sequence[ChannelInfo]) -> np.ndarray:
    """Per channel: True when any sample reached the channel's full-scale range."""
    ranges = np.array([c.range_mps2 for c in channels], dtype=np.float64)[:, None]
    return np.any(np.abs(data) >= ranges, axis=1)


def sample_stamp_ns(start_ns: int, sample_index: int, sample_rate_hz: float) -> int:
    """Time of a sample from the stream start and its index: no drift from publish jitter."""
    return int(start_ns + round(sample_index * 1e9 / sample_rate_hz))
