"""sim_bridge_node: replays a route scenario (`coach_run.CoachRun`) into the live topics of the
acquisition nodes, `aba/raw`, `gps/fix`, `gps/vel` and `tacho` (STREAM_QOS), so the onboard chain
runs unchanged with no coach (docs/design.md "Simulation bridge").

Pacing: `rate` x real time on the events' availability times (1.0 = real time). `rate: 0.0` is
the fast mode: as fast as the subscribers take it, at most `max_rate` x real time, and every
`ack_every_s` of simulated time the node waits until every reliable subscriber has acknowledged
every message, however long that takes (back-pressure, so a KEEP_LAST writer never overwrites a
message a slow reader has not got; the readers that must not lose one, localizer and recorder,
are keep-all, `LOSSLESS_QOS`, so nothing acknowledged is overwritten in a reader either;
`wait_for_all_acked` holds the GIL and costs up to a DDS heartbeat, hence not per block). Before the first event the
node waits for `wait_for_subscribers` matched subscriptions
on `aba/raw` (0: start at once). The truth JSON, register CSV and GeoJSON are written at start;
at the end the node exits (`on_end: exit`) after the last messages are acknowledged, or stays idle.
"""
from __future__ import annotations

import dataclasses
import sys
import threading
import time

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node

from aba_msgs.msg import AbaBlock, Tacho
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import NavSatFix

from aba_acquisition.diagnostics import ERROR, OK, STALE, WARN, Diagnostics
from aba_acquisition.node_runner import run_node
from aba_acquisition.params import Param, declare_all, non_negative, one_of
from aba_acquisition import topics
from aba_acquisition.qos import qos_of

from .coach_run import CoachRun
from .scenario import load_scenario
from .sim_msgs import event_to_msg

PARAMS = [
    Param('scenario', '', 'route scenario YAML (see config/scenario_example.yaml)',
          lambda v: bool(v), 'the path of a scenario file'),
    Param('rate', 1.0, 'replay speed, x real time; 0 = fast: as fast as the subscribers take it',
          non_negative, '>= 0'),
    Param('max_rate', 50.0, 'fast mode: at most this many x real time; 0 = no limit', non_negative, '>= 0'),
    Param('ack_every_s', 2.0, 'fast mode: wait for subscribers to acknowledge every this much simulated time; '
          'keep it below the STREAM_QOS depth (200) / the highest message rate (tacho 50 Hz) [s]',
          lambda v: v > 0, '> 0'),
    Param('ack_timeout_s', 10.0, 'fast mode: a subscriber slower than this to acknowledge is reported (WARN, '
          'counted); the bridge keeps waiting for it [s]', lambda v: v > 0, '> 0'),
    Param('wait_for_subscribers', 1, 'matched subscriptions to wait for on each of aba/raw, gps/fix, gps/vel and '
          'tacho before starting; 0 = none',
          non_negative, '>= 0'),
    Param('wait_timeout_s', 60.0, 'give up waiting for subscribers after this long and start anyway [s]',
          lambda v: v > 0, '> 0'),
    Param('start_time_now', False, 'stamp the run from the wall clock at start instead of the scenario start_time'),
    Param('truth_path', '', 'write the truth JSON here at start ("" = not written)'),
    Param('register_path', '', 'write the crossing register CSV here at start ("" = not written)'),
    Param('geojson_path', '', 'write the crossing register GeoJSON here at start ("" = not written)'),
    Param('cache_dir', '', 'synthesized-passage cache directory ("" = ~/.cache/aba-crossing/passages)'),
    Param('on_end', 'exit', 'when the scenario ends: exit | idle', one_of('exit', 'idle'), 'exit or idle'),
    Param('aba_frame_id', 'aba', 'header.frame_id of aba/raw'),
    Param('gps_frame_id', 'gps', 'header.frame_id of gps/fix and gps/vel'),
    Param('tacho_frame_id', 'tacho', 'header.frame_id of tacho'),
]


class SimBridgeNode(Node):
    def __init__(self) -> None:
        super().__init__('sim_bridge_node')
        self.p = declare_all(self, PARAMS)
        scenario = load_scenario(self.p['scenario'])
        if self.p['start_time_now']:
            scenario = dataclasses.replace(scenario, start_time_ns=time.time_ns())
        t0 = time.monotonic()
        self.run = CoachRun(scenario, cache_dir=self.p['cache_dir'] or None)
        self.run.write_outputs(truth=self.p['truth_path'], register=self.p['register_path'],
                               geojson=self.p['geojson_path'])
        self.get_logger().info(
            f'scenario {scenario.name}: {self.run.n_samples / self.run.fs:.1f} s, {len(scenario.crossings)} '
            f'crossings, {len(self.run.impacts)} impacts; planned in {time.monotonic() - t0:.1f} s '
            f'({self.run.passages.synthesized} passages synthesized)')
        self.pubs = {t.name: self.create_publisher(cls, t.name, qos_of(t))
                     for cls, t in ((AbaBlock, topics.ABA_RAW), (NavSatFix, topics.GPS_FIX),
                                    (TwistStamped, topics.GPS_VEL), (Tacho, topics.TACHO))}
        self.state = 'waiting for subscribers'
        self.published = {t: 0 for t in self.pubs}
        self.sim_time_s = 0.0
        self.ack_timeouts = 0
        self.ack_wait_s = 0.0
        self.error = ''
        self._wall_start = 0.0
        diag = Diagnostics(self, hardware_id=f'sim_bridge/{scenario.name}')
        diag.add_task('stream', self._status)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._replay, name='replay', daemon=True)
        self._thread.start()

    # -- replay thread ---------------------------------------------------------------------------
    def _replay(self) -> None:
        try:
            self._wait_for_subscribers()
            if not self._stop.is_set():
                self._publish_all()
        except Exception as exc:   # a failure must be visible, not a silent stop
            self.error = str(exc)
            self.state = 'failed'
            self.get_logger().error(f'replay failed: {exc}')
        if self.p['on_end'] == 'exit' and not self._stop.is_set():
            self.get_logger().info(f'scenario {self.state} ({self.ack_wait_s:.1f} s waiting for '
                                   f'acknowledgements); exiting')
            rclpy.try_shutdown()

    def _wait_for_subscribers(self) -> None:
        """Until each of the four publishers has `wait_for_subscribers` matched subscriptions: a
        subscriber matched on aba/raw but not yet on the tacho would miss the first readings."""
        need, deadline = self.p['wait_for_subscribers'], time.monotonic() + self.p['wait_timeout_s']

        def short() -> dict[str, int]:
            return {t: n for t, p in self.pubs.items() if (n := p.get_subscription_count()) < need}
        while need and short() and not self._stop.is_set():
            if time.monotonic() > deadline:
                self.get_logger().warn(f'fewer than {need} subscribers after {self.p["wait_timeout_s"]:g} s '
                                       f'({", ".join(f"{t}: {n}" for t, n in short().items())}); starting anyway')
                return
            self._stop.wait(0.02)

    def _publish_all(self) -> None:
        rate = self.p['rate'] if self.p['rate'] > 0 else self.p['max_rate']
        fast = self.p['rate'] == 0
        ack_every_ns = int(self.p['ack_every_s'] * 1e9)
        start_ns = self.run.sc.start_time_ns
        next_ack_ns = start_ns + ack_every_ns
        self.state = 'running'
        self._wall_start = time.monotonic()
        frames = dict(aba_frame=self.p['aba_frame_id'], gps_frame=self.p['gps_frame_id'],
                      tacho_frame=self.p['tacho_frame_id'])
        for ev in self.run.events():
            if self._stop.is_set():
                return
            sim_s = (ev.time_ns - start_ns) / 1e9
            if rate > 0:
                wait_s = self._wall_start + sim_s / rate - time.monotonic()
                if wait_s > 0 and self._stop.wait(wait_s):
                    return
            if fast and ev.time_ns >= next_ack_ns:
                self._wait_acked()
                next_ack_ns += ack_every_ns
            self.pubs[ev.topic].publish(event_to_msg(ev, **frames))
            self.published[ev.topic] += 1
            self.sim_time_s = sim_s
        self._wait_acked()
        self.state = 'complete'

    def _wait_acked(self) -> None:
        """Until every reliable subscriber of every topic has everything published so far: the
        pace of the slowest subscriber. Going on before would let the keep-last writer overwrite
        what a subscriber has not got, so a wait longer than `ack_timeout_s` is counted (WARN)
        and the wait goes on, while the subscriber is there and the node is not stopped."""
        t = time.monotonic()
        timeout = Duration(seconds=self.p['ack_timeout_s'])
        for pub in self.pubs.values():
            while pub.get_subscription_count() and not self._stop.is_set() and not pub.wait_for_all_acked(timeout):
                self.ack_timeouts += 1
                self.get_logger().warn(f'{pub.topic_name}: a subscriber has not acknowledged for '
                                       f'{self.p["ack_timeout_s"]:g} s; waiting for it')
        self.ack_wait_s += time.monotonic() - t

    # -- diagnostics -----------------------------------------------------------------------------
    def _status(self):
        elapsed = time.monotonic() - self._wall_start if self._wall_start else 0.0
        values = {'state': self.state, 'sim_time_s': self.sim_time_s,
                  'duration_s': self.run.n_samples / self.run.fs,
                  'x_real_time': self.sim_time_s / elapsed if elapsed > 0 else 0.0,
                  'ack_timeouts': self.ack_timeouts, 'ack_wait_s': self.ack_wait_s,
                  'subscribers': self.pubs[topics.ABA_RAW.name].get_subscription_count(),
                  **{f'published_{t.replace("/", "_")}': n for t, n in self.published.items()}}
        if self.state == 'failed':
            return ERROR, f'replay failed: {self.error}', values
        if self.state == 'waiting for subscribers':
            return STALE, 'waiting for subscribers', values
        if self.ack_timeouts:
            return WARN, f'{self.ack_timeouts} slow acknowledgements: a subscriber holds the replay back', values
        return OK, f'scenario {self.state}', values

    def destroy_node(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)
        super().destroy_node()


def main(argv=None) -> int:
    return run_node(SimBridgeNode, argv)


if __name__ == '__main__':
    sys.exit(main())
