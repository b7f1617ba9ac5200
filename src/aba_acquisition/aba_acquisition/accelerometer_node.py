"""accelerometer_node: publishes blocks of all axle-box accelerometer channels on `aba/raw`
(thesis 4.2.1, 5.2.1: accelerometers on the axle boxes of one bogie, 25.6 kHz).

The source (`source` = simulated | file | nidaqmx, see `accel_sources`) is read in blocks of
`block_samples` by an acquisition thread. Each block carries a sequence number (+1 per block,
also across lost blocks), the index of its first sample and a stamp computed from that index
and the stream start (`channels.sample_stamp_ns`), so publish jitter never moves a stamp.
Software sources are paced by the sample clock (`accel_sources.SampleClock`). Late blocks
(published more than one block period after their last sample) and lost blocks (a backlog
beyond `max_backlog_s`, a DAQ read error) are counted and shown on /diagnostics with the
rate and the clipping.
"""
from __future__ import annotations

import sys
import threading
import time

from rclpy.node import Node

from aba_msgs.msg import AbaBlock

from . import topics
from .accel_sources import FileSource, NidaqmxSource, SampleClock, SampleSource, SimulatedSource
from .channels import Block, channels_from_lists, sample_stamp_ns
from .diagnostics import ERROR, OK, WARN, Diagnostics, RateCounter
from .msg_conv import block_to_msg
from .node_runner import run_node
from .params import Param, declare_all, non_negative, one_of, positive
from .qos import qos_of
from .tacho import SpeedProfile

_NAMES = ['a1_left_z', 'a1_right_z', 'a2_left_z', 'a2_right_z',
          'a1_left_x', 'a1_right_x', 'a2_left_x', 'a2_right_x']

PARAMS = [
    Param('source', 'simulated', 'sample source: simulated | file | nidaqmx',
          one_of('simulated', 'file', 'nidaqmx'), 'one of simulated, file, nidaqmx'),
    Param('sample_rate_hz', 25600.0, 'sampling frequency [Hz] (thesis 4.2.1: 25.6 kHz)',
          positive, '> 0'),
    Param('block_samples', 1280, 'samples per channel per published block (1280 = 50 ms)',
          positive, '> 0'),
    Param('frame_id', 'aba', 'header.frame_id of the blocks'),
    Param('topic', topics.ABA_RAW.name, 'output topic'),
    Param('channel_names', _NAMES, 'unique channel names'),
    Param('channel_axles', [1, 1, 2, 2, 1, 1, 2, 2], 'axle of each channel, 1 = front axle'),
    Param('channel_sides', ['left', 'right'] * 4, 'left | right, seen in the forward direction'),
    Param('channel_axes', ['vertical'] * 4 + ['longitudinal'] * 4, 'vertical | longitudinal'),
    Param('channel_offsets_from_gps_m', [1.25, 1.25, -1.25, -1.25] * 2,
          'longitudinal axle-box position relative to the GPS antenna, + towards the front [m]'),
    Param('channel_ranges_mps2', [500.0] * 8, 'full-scale range per channel; |a| >= range is clipping [m/s^2]'),
    Param('max_backlog_s', 2.0, 'software pacing: further behind than this and blocks are declared lost [s]',
          positive, '> 0'),
    Param('sim_seed', 1, 'simulated: random seed'),
    Param('sim_profile_times_s', [0.0], 'simulated: speed profile times, from 0, increasing [s]'),
    Param('sim_profile_speeds_mps', [21.0], 'simulated: speed profile speeds (thesis 2.3: 21 m/s) [m/s]'),
    Param('sim_profile_loop', False, 'simulated: repeat the speed profile'),
    Param('sim_rms_at_ref_mps2', 15.0, 'simulated: RMS vibration at the reference speed [m/s^2]', positive, '> 0'),
    Param('sim_ref_speed_mps', 21.0, 'simulated: reference speed [m/s]', positive, '> 0'),
    Param('file_path', '', 'file: WAV, NPY or CSV with (n_samples, n_channels)'),
    Param('file_scale', 1.0, 'file: factor from file values to m/s^2'),
    Param('file_loop', False, 'file: start again at the end instead of stopping'),
    Param('daq_physical_channels', [f'cDAQ1Mod1/ai{i % 4}' if i < 4 else f'cDAQ1Mod2/ai{i % 4}'
                                    for i in range(8)], 'nidaqmx: physical channel per channel'),
    Param('daq_sensitivities_mv_per_g', [10.0] * 8, 'nidaqmx: IEPE sensitivity per channel [mV/g]'),
    Param('daq_excitation_current_a', 0.002, 'nidaqmx: IEPE excitation current [A] (NI 9234: 2 mA)',
          non_negative, '>= 0'),
    Param('daq_buffer_s', 10.0, 'nidaqmx: driver buffer length [s]', positive, '> 0'),
    Param('wait_for_subscribers', 0, 'start acquiring only once this many subscribers matched (file '
          'replay from the first sample, benchmarks); 0 starts at once', non_negative, '>= 0'),
    Param('restart_backoff_s', 1.0, 'wait before restarting a failed source [s]', positive, '> 0'),
]


def build_source(p: dict, n_channels: int) -> SampleSource:
    """The source the parameters choose (ValueError on inconsistent parameters)."""
    if p['source'] == 'simulated':
        profile = SpeedProfile(p['sim_profile_times_s'], p['sim_profile_speeds_mps'], p['sim_profile_loop'])
        return SimulatedSource(n_channels, p['sample_rate_hz'], p['sim_seed'], profile,
                               rms_at_ref_mps2=p['sim_rms_at_ref_mps2'], ref_speed_mps=p['sim_ref_speed_mps'])
    if p['source'] == 'file':
        if not p['file_path']:
            raise ValueError("parameter 'file_path' must name a WAV, NPY or CSV file for source 'file'")
        return FileSource(p['file_path'], n_channels, p['sample_rate_hz'], p['file_scale'], p['file_loop'])
    if len(p['daq_physical_channels']) != n_channels:
        raise ValueError(f"daq_physical_channels has {len(p['daq_physical_channels'])} entries but "
                         f'channel_names has {n_channels}')
    return NidaqmxSource(p['daq_physical_channels'], p['sample_rate_hz'], p['channel_ranges_mps2'],
                         p['daq_sensitivities_mv_per_g'], p['daq_excitation_current_a'], p['daq_buffer_s'])


class AccelerometerNode(Node):
    def __init__(self) -> None:
        super().__init__('accelerometer_node')
        self.p = declare_all(self, PARAMS)
        self.channels = channels_from_lists(
            self.p['channel_names'], self.p['channel_axles'], self.p['channel_sides'],
            self.p['channel_axes'], self.p['channel_offsets_from_gps_m'], self.p['channel_ranges_mps2'])
        self.n = self.p['block_samples']
        self.source = build_source(self.p, len(self.channels))
        self.fs = self.source.sample_rate_hz      # a DAQ reports the rate it really runs at
        self.pub = self.create_publisher(AbaBlock, self.p['topic'], qos_of(topics.ABA_RAW))

        self.published = 0
        self.late_blocks = 0
        self.lost_blocks = 0
        self.lost_samples = 0
        self.read_errors = 0
        self.clipped_blocks = [0] * len(self.channels)
        self._clipped_seen = 0
        self.state = 'starting'
        self._rate = RateCounter(self.fs / self.n)
        diag = Diagnostics(self, hardware_id=f"accelerometers/{self.p['source']}")
        diag.add_task('rate', self._rate.take)
        diag.add_task('drops', self._drops_status)
        diag.add_task('clipping', self._clipping_status)
        diag.add_task('source', self._source_status)

        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='acquisition', daemon=True)
        self._thread.start()
        self.get_logger().info(f"{len(self.channels)} channels at {self.fs:g} Hz from {self.p['source']}, "
                               f'blocks of {self.n} samples on {self.p["topic"]}')

    # -- acquisition thread ---------------------------------------------------------------------
    def _run(self) -> None:
        while self.pub.get_subscription_count() < self.p['wait_for_subscribers']:
            if self._stop.wait(0.05):
                return
        start_ns = self.source.start()
        clock = SampleClock(start_ns, self.fs, self.n, self.p['max_backlog_s'])
        index = seq = 0
        self.state = 'running'
        while not self._stop.is_set():
            if not self.source.hardware_paced:
                skip = clock.blocks_to_skip(index, time.time_ns())
                if skip:
                    self.source.skip(skip * self.n)
                    index, seq = self._count_loss(index, seq, skip * self.n, skip)
                wait_s = (clock.due_ns(index) - time.time_ns()) / 1e9
                if wait_s > 0 and self._stop.wait(wait_s):
                    break
            try:
                data = self.source.read(self.n)
            except Exception as exc:     # a DAQ error: count, restart, make the gap visible
                self.read_errors += 1
                self.get_logger().error(f'source read failed: {exc}; restarting')
                index, seq = self._restart(start_ns, index, seq)
                continue
            if data.shape[1] == 0:
                self.state = 'exhausted'
                self.get_logger().warn('sample file ended; no more blocks')
                return
            block = Block(sequence=seq, first_sample_index=index, sample_rate_hz=self.fs,
                          stamp_ns=sample_stamp_ns(start_ns, index, self.fs), channels=self.channels,
                          data=data)
            self.pub.publish(block_to_msg(block, self.p['frame_id']))
            if time.time_ns() - clock.due_ns(index) > self.n * 1e9 / self.fs:
                self.late_blocks += 1
            for i, c in enumerate(block.clipped):
                self.clipped_blocks[i] += int(c)
            self.published += 1
            self._rate.tick()
            index += data.shape[1]
            seq += 1
        self.state = 'stopped'

    def _count_loss(self, index: int, seq: int, samples: int, blocks: int) -> tuple[int, int]:
        self.lost_samples += samples
        self.lost_blocks += blocks
        self.get_logger().warn(f'{samples} samples ({blocks} blocks) lost from sample {index}')
        return index + samples, seq + blocks

    def _restart(self, start_ns: int, index: int, seq: int) -> tuple[int, int]:
        try:
            self.source.close()
        except Exception as exc:
            self.get_logger().warn(f'closing the failed source: {exc}')
        while not self._stop.wait(self.p['restart_backoff_s']):
            try:
                self.source = build_source(self.p, len(self.channels))
                now_ns = self.source.start()
                break
            except Exception as exc:
                self.read_errors += 1
                self.get_logger().error(f'restarting the source failed: {exc}')
        else:
            return index, seq
        # the stream restarts at the sample due now: the samples in between are lost
        resume = -(-round((now_ns - start_ns) * self.fs / 1e9) // self.n) * self.n
        missing = max(0, resume - index)
        return self._count_loss(index, seq, missing, -(-missing // self.n)) if missing else (index, seq)

    # -- diagnostics ----------------------------------------------------------------------------
    def _drops_status(self):
        values = {'published': self.published, 'late_blocks': self.late_blocks,
                  'lost_blocks': self.lost_blocks, 'lost_samples': self.lost_samples,
                  'read_errors': self.read_errors}
        if self.lost_blocks or self.read_errors:
            return WARN, f'{self.lost_samples} samples lost, {self.read_errors} read errors', values
        if self.late_blocks:
            return WARN, f'{self.late_blocks} blocks late, none lost', values
        return OK, 'no late or lost blocks', values

    def _clipping_status(self):
        values = {c.name: n for c, n in zip(self.channels, self.clipped_blocks)}
        total = sum(self.clipped_blocks)
        new, self._clipped_seen = total - self._clipped_seen, total
        if new:
            hit = [c.name for c, n in zip(self.channels, self.clipped_blocks) if n]
            return WARN, f'clipping on {", ".join(hit)}', values
        return OK, 'no clipping in the last period' if total == 0 else 'clipped earlier, not now', values

    def _source_status(self):
        level = {'running': OK, 'starting': OK, 'exhausted': WARN, 'stopped': WARN}.get(self.state, ERROR)
        return level, f"{self.p['source']} source {self.state}", {'state': self.state}

    def destroy_node(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.source.close()
        self.get_logger().info(
            f'stopped: {self.published} blocks published, {self.late_blocks} late, {self.lost_blocks} lost '
            f'({self.lost_samples} samples), {self.read_errors} read errors')
        super().destroy_node()


def main(argv=None) -> int:
    return run_node(AccelerometerNode, argv)


if __name__ == '__main__':
    sys.exit(main())
