"""`detector_node`: crossings/passage -> crossings/assessment, one DiagnosticStatus per crossing on
/diagnostics, and a row per assessment in the health database (thesis 5.2.1, 5.3.3).

A thin shell: parameters and messages are translated here, the verdict comes from
`evaluation.evaluate`, the same core the offline tools run. Parameters: see `PARAMS` and
`config/detector.yaml` (`--ros-args --params-file`).
"""
from __future__ import annotations

import collections
import dataclasses
import sqlite3
import sys
import time

from aba_msgs.msg import CrossingAssessment, CrossingHealth, CrossingPassage
from rclpy.node import Node

from aba_acquisition import topics
from aba_acquisition.held_publisher import HeldPublisher
from aba_acquisition.node_runner import run_node
from aba_acquisition.diagnostics import ERROR, OK, WARN, Diagnostics, make_status
from aba_acquisition.params import Param, declare_all, non_negative, positive
from aba_acquisition.qos import qos_of

from . import SOFTWARE_VERSION
from .assess import DEFAULT_CONFIG
from .assessment_conv import assessment_to_msg, diagnostic_values, health_to_msg, health_values
from .calibration import Calibration
from .crossing_db import CrossingStore
from .crossing_verdict import CrossingCollector
from .evaluation import DEFAULT_ERROR_SEVERITY, detector_settings, evaluate
from .health_db import HealthDB, HealthDBError, health_record
from .passage_conv import passage_from_msg

LATENCY_WINDOW = 100          # passages over which the processing time is summarized


def _band_ok(v) -> bool:
    return len(v) == 2 and 0 < v[0] < v[1]


PARAMS = [
    Param('calibration_file', '', 'calibration YAML written by crossing-calibrate; empty: every '
          'crossing is reported "not calibrated"'),
    Param('band1_hz', list(DEFAULT_CONFIG.band1_hz), 'first SAWP band [Hz] (thesis 5.3.2: 230-350)',
          _band_ok, 'two frequencies 0 < f1 < f2'),
    Param('band2_hz', list(DEFAULT_CONFIG.band2_hz), 'second SAWP band [Hz] (thesis 5.3.2: 460-650)',
          _band_ok, 'two frequencies 0 < f1 < f2'),
    Param('dj', DEFAULT_CONFIG.dj, 'wavelet scale step [octaves]', positive, '> 0'),
    Param('type1_band1_threshold', DEFAULT_CONFIG.type1_band1_threshold,
          'type 1 if normalized SAWP[band1] at the impact >= this (thesis 5.3.3: 1)', positive, '> 0'),
    Param('type1_band2_threshold', DEFAULT_CONFIG.type1_band2_threshold,
          '... and SAWP[band2] at the impact >= this (thesis 5.3.3: 0.6)', positive, '> 0'),
    Param('type2_band2_threshold', DEFAULT_CONFIG.type2_band2_threshold,
          'type 2 if more than one position has SAWP[band2] >= this (thesis 5.3.3: 0.3)', positive, '> 0'),
    Param('type2_min_separation_s', DEFAULT_CONFIG.type2_min_separation_s,
          'band-2 peaks closer than this are one position [s]', positive, '> 0'),
    Param('type2_min_prominence_ratio', DEFAULT_CONFIG.type2_min_prominence_ratio,
          'a band-2 peak must stand out of its valley by this fraction of its height', positive, '> 0'),
    Param('error_severity', DEFAULT_ERROR_SEVERITY,
          'a detection with severity >= this is ERROR, below it WARN (1 = at the threshold)', positive, '> 0'),
    Param('db_path', 'crossing_health.sqlite', 'SQLite health history appended with every assessment; '
          'empty: no database'),
    Param('run_id', '', 'run id stored with the assessments; empty: the passage\'s own run_id'),
    Param('diagnostics_period_s', 1.0, 'period of the node\'s own /diagnostics status [s]', positive, '> 0'),
    Param('warn_latency_s', 1.0, 'own status WARN when a passage took longer than this to assess [s]',
          non_negative, '>= 0'),
    Param('wait_for_subscribers', 0, 'hold the assessments until this many subscriptions matched (recorder, '
          'monitor); 0 = publish at once', non_negative, '>= 0'),
    Param('wait_timeout_s', 30.0, 'then publish anyway [s]', positive, '> 0'),
    Param('instrumented_wheels', 0, 'wheel passages per crossing pass: the crossing verdict is published as soon '
          'as this many have arrived; 0 = unknown: when the next crossing\'s passage arrives or after '
          'crossing_timeout_s', non_negative, '>= 0'),
    Param('crossing_timeout_s', 2.0, 'publish a crossing verdict this long after its last wheel passage if the '
          'pass is not complete by then [s] (the localizer emits the wheels of a pass together)', positive, '> 0'),
]

class DetectorNode(Node):
    def __init__(self) -> None:
        super().__init__('detector_node')
        p = declare_all(self, PARAMS)
        self._config, self._error_severity = detector_settings(p)
        self._calibration = None
        if p['calibration_file']:
            self._calibration = Calibration.load(p['calibration_file'])
            self._calibration.check_config(self._config)
        self._run_id = p['run_id']
        self._warn_latency_s = p['warn_latency_s']
        self._calibration_file = p['calibration_file']
        self._db = HealthDB(p['db_path']) if p['db_path'] else None
        self._db_path = p['db_path']
        self._counts = collections.Counter()
        self._latency_s = collections.deque(maxlen=LATENCY_WINDOW)
        self._last_db_error = ''
        self._pub = HeldPublisher(self, CrossingAssessment, topics.ASSESSMENT.name, qos_of(topics.ASSESSMENT),
                                  p['wait_for_subscribers'], p['wait_timeout_s'])
        self._health_pub = HeldPublisher(self, CrossingHealth, topics.CROSSING_HEALTH.name,
                                         qos_of(topics.CROSSING_HEALTH), p['wait_for_subscribers'],
                                         p['wait_timeout_s'])
        self._collector = CrossingCollector(self._calibration, self._config, self._error_severity,
                                            p['instrumented_wheels'])
        self._store = CrossingStore(self._db, self._config) if self._db is not None else None
        self._crossing_timeout_s = p['crossing_timeout_s']
        self._last_passage_t = time.monotonic()
        self.create_timer(min(0.25, self._crossing_timeout_s / 4), self._on_timer)
        self._diag = Diagnostics(self, 'detector_node', p['diagnostics_period_s'])
        self._diag.add_task('detector', self._health)
        self.create_subscription(CrossingPassage, topics.PASSAGE.name, self._on_passage, qos_of(topics.PASSAGE))
        keys = 0 if self._calibration is None else len(self._calibration.models)
        self.get_logger().info(f'detector ready: calibration {self._calibration_file or "none"} ({keys} keys), '
                               f'health db {self._db_path or "off"}')

    def _on_passage(self, msg: CrossingPassage) -> None:
        t0 = time.perf_counter()
        self._counts['passages'] += 1
        try:
            passage = passage_from_msg(msg)
        except (ValueError, IndexError) as exc:   # a malformed passage is reported, not dropped silently
            self._counts['invalid'] += 1
            self.get_logger().error(f'invalid passage for crossing {msg.crossing_id!r}: {exc}')
            self._diag.publish([make_status(msg.crossing_id, msg.crossing_id, ERROR, f'invalid passage: {exc}',
                                            {'run_id': msg.run_id, 'channel': msg.channel_name})])
            return
        if self._run_id:
            passage = dataclasses.replace(passage, run_id=self._run_id)
        ev = evaluate(passage, self._calibration, self._config, self._error_severity)
        out = assessment_to_msg(passage, ev.assessment, ev.calibration_state, ev.level, ev.message,
                                self._config, SOFTWARE_VERSION)
        self._pub.publish(out)
        self._diag.publish([make_status(f'{passage.crossing_id} {passage.wheel} wheel', passage.crossing_id,
                                        ev.level, ev.message, diagnostic_values(out, passage.flags))])
        self._publish_verdicts(self._collector.add(passage, ev))
        self._last_passage_t = time.monotonic()
        self._counts['assessed' if ev.assessed else 'not_assessed'] += 1
        if self._db is not None:
            try:
                self._db.append(health_record(passage, ev, self._config, SOFTWARE_VERSION))
                self._counts['db_rows'] += 1
            except (sqlite3.Error, HealthDBError) as exc:
                self._counts['db_errors'] += 1
                self._last_db_error = str(exc)
                self.get_logger().error(f'health db {self._db_path}: {exc}')
        self._latency_s.append(time.perf_counter() - t0)

    def _on_timer(self) -> None:
        if self._collector.pending and time.monotonic() - self._last_passage_t >= self._crossing_timeout_s:
            self._publish_verdicts(self._collector.flush())

    def _publish_verdicts(self, verdicts) -> None:
        """crossings/health and the crossing's /diagnostics status from its crossing verdict."""
        for v in verdicts:
            if self._store is not None:          # stored first: whoever saw the message finds the row
                try:
                    self._store.append(v)
                except (sqlite3.Error, HealthDBError) as exc:
                    self._counts['db_errors'] += 1
                    self._last_db_error = str(exc)
                    self.get_logger().error(f'health db {self._db_path}: {exc}')
            self._health_pub.publish(health_to_msg(v))
            self._diag.publish([make_status(v.crossing_id, v.crossing_id, v.level, v.message, health_values(v))])
            self._counts['crossings'] += 1

    def _health(self) -> tuple[int, str, dict]:
        c = self._counts
        lat = list(self._latency_s)
        values = {'passages': c['passages'], 'assessed': c['assessed'], 'not_assessed': c['not_assessed'],
                  'crossing_verdicts': c['crossings'], 'crossing_pending': self._collector.pending,
                  'invalid_passages': c['invalid'], 'db_rows': c['db_rows'], 'db_errors': c['db_errors'],
                  'calibration_file': self._calibration_file or 'none', 'db_path': self._db_path or 'off',
                  'processing_mean_s': sum(lat) / len(lat) if lat else 0.0,
                  'processing_max_s': max(lat) if lat else 0.0}
        if c['db_errors']:
            return ERROR, f'health db write failed: {self._last_db_error}', values
        if c['invalid']:
            return WARN, f'{c["invalid"]} invalid passages', values
        if self._calibration is None:
            return WARN, 'no calibration file: crossings are not assessed', values
        if lat and max(lat) > self._warn_latency_s:
            return WARN, f'slow: a passage took {max(lat):.2f} s', values
        return OK, f'{c["passages"]} passages, {c["assessed"]} assessed', values

    def finish(self) -> None:
        """On SIGINT/SIGTERM (context still up, `run_node`): the pass still open gets its verdict."""
        self._publish_verdicts(self._collector.flush())

    def destroy_node(self) -> None:
        if self._db is not None:
            self._db.close()
        if self._store is not None:
            self._store.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(DetectorNode, args)


if __name__ == '__main__':
    sys.exit(main())
