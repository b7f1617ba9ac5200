"""`aba-record`: records the suite's topics into a ROS 2 MCAP bag (`ros2 bag record` is not on PyPI).

Thin ROS shell around `bag.BagWriter` + `bag.BackgroundWriter`: raw (CDR) subscriptions with the
QoS of `aba_acquisition.qos`, messages handed to the writer thread (the executor never waits for
the disk), size/duration splitting, a free-disk-space guard and `/diagnostics`
("aba_record: recording": written, dropped, MB/s, free disk). The recorder's failure is the
run's failure: below the free-space limit it does not start (one line, exit code 2); a write
error (full disk) or the guard stopping it later ends the process with one line
``aba-record: error: ...`` and exit code 1, the bag kept as far as it is on disk.
Disk retention of the earlier runs
(`retention_max_gb`, `retention_max_days`, `retention_min_free_mb`; `retention`, "aba_record: retention") and the PC/GPS
clock offset of the run in its metadata (`clock_check`, custom_data `clock_check`).

    aba-record -o run_0612 --coach coach-7 --split-duration-s 600
    aba-record --topics aba/raw tacho --compression lz4
    aba-record --params-file record.yaml        # parameters of node "aba_record"
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import threading
from datetime import datetime, UTC
from pathlib import Path
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import TimeReference

from . import bag, diagnostics
from .clock_check import ClockCheck
from .msg_conv import message_type_class, stamp_to_ns
from .node_runner import run_node
from .params import Param, declare_all, non_negative, one_of, positive
from . import topics
from .qos import lossless_qos_of, qos_of, spec_of
from .retention import Retention

RETENTION_PERIOD_S = 60.0   # how often the retention limits are enforced while recording
RETENTION_JOIN_S = 30.0     # on close, how long a deletion in progress may still take

RESERVE_BYTES = 256 << 10   # kept free next to the bag for cutting it back and metadata.yaml on a full disk

PARAMS = (
    Param('output', '', 'bag directory to create (a path ending in .mcap: one file); "" = aba_<UTC time>'),
    Param('topics', list(topics.RECORDED), 'topics to record (default: all the suite\'s topics)',
          lambda v: len(v) > 0, 'at least one topic'),
    Param('compression', 'zstd', 'MCAP chunk compression', one_of(*bag.COMPRESSIONS), 'zstd, lz4 or none'),
    Param('chunk_size_kb', 1024, 'uncompressed MCAP chunk size; a span is written when its messages of one kind '
          '(ABA blocks, the others) fill it; a SIGKILL loses at most the span in progress [kB]', positive, '> 0'),
    Param('block_chunk_size_kb', 256, 'uncompressed size of the ABA blocks\' chunks of their own, each with an index '
          'record of its blocks\' headers (smaller: less decompressed per crossing window, more records) [kB]',
          positive, '> 0'),
    Param('block_compression', '', 'compression of the ABA blocks\' chunks, "" = as `compression`; zstd shrinks '
          '16-bit ADC samples to ~52 %, 24-bit or noise-like ones to ~92 %; none: the batch path reads a crossing '
          'window\'s chunks in place instead of decompressing them (~0.9 GB/s)', one_of('', *bag.COMPRESSIONS),
          '"", zstd, lz4 or none'),
    Param('flush_interval_s', 2.0, 'a span older than this is written even if not full [s]', positive, '> 0'),
    Param('split_size_mb', 0.0, 'start a new file above this size, 0 = never [MB]', non_negative, '>= 0'),
    Param('split_duration_s', 0.0, 'start a new file after this log time span, 0 = never [s]',
          non_negative, '>= 0'),
    Param('min_free_disk_mb', 500.0, 'stop recording (ERROR diagnostic) below this free disk space [MB]',
          non_negative, '>= 0'),
    Param('max_queue_mb', 64.0, 'messages waiting for the writer thread beyond this are dropped [MB]',
          positive, '> 0'),
    Param('coach', '', 'measurement coach, written in the bag\'s aba_run metadata'),
    Param('run_id', '', 'run identifier for the metadata ("" = run_<UTC time>)'),
    Param('retention_max_gb', 0.0, 'keep the runs in the output\'s folder within this size, deleting the raw '
          'data of the oldest finished runs (passages and assessments kept), 0 = no limit [GB]',
          non_negative, '>= 0'),
    Param('retention_max_days', 0.0, 'delete the raw data of finished runs older than this, 0 = never [days]',
          non_negative, '>= 0'),
    Param('retention_min_free_mb', 0.0, 'delete the raw data of the oldest finished runs while the disk has less '
          'free space than this (checked at start and every minute); 0 = off, else >= min_free_disk_mb [MB]',
          non_negative, '>= 0'),
)


def qos_to_dicts(qos: QoSProfile) -> list[dict]:
    return bag.offered_qos(spec_of(qos))


class RecorderNode(Node):
    """Subscribes raw to every topic once its type is known and hands the bytes to the writer."""

    def __init__(self, params_files: tuple[str, ...] = (), **overrides: Any) -> None:
        super().__init__('aba_record', parameter_overrides=[rclpy.parameter.Parameter(k, value=v)
                                                            for k, v in overrides.items()])
        p = declare_all(self, PARAMS)
        now = datetime.now(UTC).strftime('%Y%m%dT%H%M%SZ')
        output = p['output'] or f'aba_{now}'
        if p['retention_min_free_mb'] and p['retention_min_free_mb'] < p['min_free_disk_mb']:
            raise ValueError(f"retention_min_free_mb {p['retention_min_free_mb']} must be 0 or >= min_free_disk_mb "
                             f"{p['min_free_disk_mb']}: retention must make room before the guard stops a run")
        self.retention = Retention(Path(output).absolute().parent, Path(output),
                                   max_bytes=int(p['retention_max_gb'] * 1e9) if p['retention_max_gb'] else None,
                                   max_age_s=p['retention_max_days'] * 86400 if p['retention_max_days'] else None,
                                   min_free_bytes=(int(p['retention_min_free_mb'] * 1e6)
                                                   if p['retention_min_free_mb'] else None),
                                   log=self.get_logger().info)
        min_free_bytes = int(p['min_free_disk_mb'] * 1e6)
        low_disk = bag.low_disk_error(output, min_free_bytes)
        if low_disk and self.retention.enabled:   # make room now, before refusing; else the thread does it
            self.retention.enforce()
            low_disk = bag.low_disk_error(output, min_free_bytes)
        if low_disk:    # say so and exit non-zero (run_node), rather than "recording" nothing
            raise RuntimeError(f'not recording into {output}: {low_disk} (min_free_disk_mb)')
        self.exit_code = 0
        self.topics = [bag.normalize_topic(self.resolve_topic_name(t)) for t in p['topics']]
        # params_files: the --params-file(s) of the run (a bring-up profile), for aba-export's manifest
        metadata = bag.run_metadata(coach=p['coach'], run_id=p['run_id'], parameters=p, recorder='aba-record',
                                    params_files=[os.path.abspath(f) for f in params_files])
        self.run_id = metadata['run_id']
        writer = bag.BagWriter(output, metadata, reserve_bytes=RESERVE_BYTES, compression=p['compression'],
                               chunk_size=p['chunk_size_kb'] * 1024, block_chunk_size=p['block_chunk_size_kb'] * 1024,
                               block_compression=p['block_compression'] or None,
                               flush_interval_s=p['flush_interval_s'],
                               split_size_bytes=int(p['split_size_mb'] * 1e6) or None,
                               split_duration_s=p['split_duration_s'] or None)
        self.background = bag.BackgroundWriter(writer, max_queue_bytes=int(p['max_queue_mb'] * 1e6),
                                               min_free_bytes=min_free_bytes)
        self._subs: dict[str, Any] = {}
        self._diag = diagnostics.Diagnostics(self, hardware_id='aba-record')
        self._diag.add_task('recording', self._status)
        self._watch = self.create_timer(0.5, self._check_failed)
        self.clock_check = ClockCheck()
        self.create_subscription(TimeReference, topics.GPS_TIME_REFERENCE.bag_name, self._on_time_reference,
                                 qos_of(topics.GPS_TIME_REFERENCE))
        self._retention_stop = threading.Event()
        self._retention_thread = threading.Thread(target=self._retention_loop, name='retention', daemon=True)
        if self.retention.enabled:
            self._diag.add_task('retention', self.retention.status)
            self._retention_thread.start()
        self._subscribe_known()
        if len(self._subs) < len(self.topics):
            self._discovery = self.create_timer(0.5, self._subscribe_known)
        self.get_logger().info(f'recording {len(self.topics)} topics into {writer.path}')

    def _subscribe_known(self) -> None:
        """Suite topics by their known type; any other topic as soon as a publisher shows its type."""
        discovered = dict(self.get_topic_names_and_types())
        for topic in list(self.topics):
            if topic in self._subs:
                continue
            msgtype = topics.msgtype_of(topic, discovered)
            if msgtype is None:
                continue
            # recording must not lose a message: the suite topics' lossless profile (keep-all for the
            # streams, so a recorder lagging behind a fast replay holds the writer back instead of
            # having its unread samples overwritten)
            known = topics.by_name(topic)
            qos = lossless_qos_of(known) if known else self._publisher_qos(topic)
            try:
                self.background.declare(topic, msgtype, qos_to_dicts(qos))
            except ValueError as exc:   # a type the bag typestore does not know: say so, record the rest
                self.get_logger().error(f'not recording {topic}: {exc}')
                self.topics.remove(topic)
                continue
            self._subs[topic] = self.create_subscription(
                message_type_class(msgtype), topic, self._callback(topic, bag.normalize_msgtype(msgtype)), qos,
                raw=True)
        if len(self._subs) == len(self.topics) and hasattr(self, '_discovery'):
            self._discovery.cancel()

    def _publisher_qos(self, topic: str) -> QoSProfile:
        """Reliable unless a publisher is best effort (a best-effort one cannot serve a reliable reader)."""
        infos = self.get_publishers_info_by_topic(topic)
        best_effort = any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
        return QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
                          else ReliabilityPolicy.RELIABLE)

    def _callback(self, topic: str, msgtype: str):
        submit, clock = self.background.submit, self.get_clock()

        def on_message(cdr: bytes) -> None:
            submit(topic, msgtype, cdr, clock.now().nanoseconds)
        return on_message

    def _check_failed(self) -> None:
        """A recorder that cannot record ends the run: one line on the console, exit code 1."""
        if self.background.state in ('disk_full', 'error') and not self.exit_code:
            print(f'aba-record: error: {self.background.error}', file=sys.stderr, flush=True)
            self.exit_code = 1

    def _status(self):
        s = self.background.stats()
        missing = [t for t in self.topics if t not in self._subs]
        values = {k: v for k, v in s.items() if k != 'error'}
        values.update(path=str(self.background.writer.path), run_id=self.run_id)
        values['waiting_for_type'] = ' '.join(missing)
        if s['state'] != 'recording':
            return diagnostics.ERROR, s['error'] or f'recording {s["state"]}', values
        if s['dropped']:
            return diagnostics.WARN, f'{s["dropped"]} messages dropped', values
        if missing:
            return diagnostics.WARN, f'type of {len(missing)} topics not known yet', values
        return diagnostics.OK, f'recording {s["mb_per_s"]:.3g} MB/s', values

    def destroy_node(self) -> None:
        """After `run_node` has run the callbacks of what had arrived: close the bag."""
        self.close()
        super().destroy_node()

    def _on_time_reference(self, msg: TimeReference) -> None:
        self.clock_check.add(stamp_to_ns(msg.header.stamp), stamp_to_ns(msg.time_ref))

    def _retention_loop(self) -> None:
        """On a thread of its own (rewriting an old run takes seconds): at start, then periodically."""
        while not self._retention_stop.is_set():
            self.retention.enforce()
            self._retention_stop.wait(RETENTION_PERIOD_S)

    def close(self) -> None:
        self._retention_stop.set()
        if self._retention_thread.is_alive():   # a run being rewritten: let it finish (it is crash-safe anyway)
            self._retention_thread.join(RETENTION_JOIN_S)
        self.background.writer.metadata['clock_check'] = json.dumps(self.clock_check.summary())
        self.background.close()
        self._check_failed()    # closing can fail too (no room for the footer)
        s = self.background.stats()
        # printed, not logged: the last line of the run, also when /rosout has no subscriber left
        print(f'aba-record: closed {self.background.writer.path}: {s["written"]} messages written, '
              f'{s["dropped"]} dropped, {len(self.background.writer.files)} files'
              + (f'; {s["error"]}' if s['error'] else ''), file=sys.stderr)


def parse_args(argv: list[str]) -> tuple[dict[str, Any], list[str]]:
    """CLI options -> parameter overrides (only those given) and the remaining ROS arguments."""
    ap = argparse.ArgumentParser(prog='aba-record', description=__doc__.split('\n')[0],
                                 epilog='Any --ros-args ... are passed to the node (e.g. -p name:=value).')
    ap.add_argument('-o', '--output', help='bag directory (or NAME.mcap for one file)')
    ap.add_argument('--topics', nargs='+', help='topics to record (default: all the suite\'s topics)')
    ap.add_argument('--compression', choices=sorted(bag.COMPRESSIONS))
    ap.add_argument('--chunk-size-kb', type=int)
    ap.add_argument('--block-chunk-size-kb', type=int)
    ap.add_argument('--block-compression', choices=sorted(bag.COMPRESSIONS))
    ap.add_argument('--split-size-mb', type=float)
    ap.add_argument('--split-duration-s', type=float)
    ap.add_argument('--min-free-disk-mb', type=float)
    ap.add_argument('--coach')
    ap.add_argument('--run-id')
    ap.add_argument('--retention-max-gb', type=float)
    ap.add_argument('--retention-max-days', type=float)
    ap.add_argument('--retention-min-free-mb', type=float)
    ap.add_argument('--params-file', help='YAML with parameters of node "aba_record"')
    ros_args: list[str] = []
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        argv, ros_args = argv[:i], argv[i:]
    ns = vars(ap.parse_args(argv))
    params_file = ns.pop('params_file')
    if params_file:
        ros_args = (ros_args or ['--ros-args']) + ['--params-file', params_file]
    return {k: v for k, v in ns.items() if v is not None}, ros_args


def main(argv: list[str] | None = None) -> int:
    overrides, ros_args = parse_args(sys.argv[1:] if argv is None else argv)
    params_files = tuple(ros_args[i + 1] for i, a in enumerate(ros_args[:-1]) if a == '--params-file')
    return run_node(RecorderNode, ['aba-record'] + ros_args, name='aba-record', params_files=params_files,
                    **overrides)

if __name__ == '__main__':
    sys.exit(main())
