"""Latency of the real detector_node per passage: publish a CrossingPassage -> CrossingAssessment
received (DDS both ways, message conversion, CWT/SAWP, rules, /diagnostics, SQLite append).

    source tools/env.sh && python src/crossing_detector/benchmarks/bench_detector_node.py [--n 40]

Windows: synthetic passages (test/synthetic_passages.py) of 0.4 s (10,240 samples: the localizer's
3 m window at ~7.5 m/s) and 1.0 s (25,600 samples: 3 m at 3 m/s). Sequential: one passage in
flight at a time; burst: all passages published at once (throughput).
"""
from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / 'test'))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_DOMAIN_ID', str(50 + os.getpid() % 40))

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from aba_msgs.msg import CrossingAssessment, CrossingPassage  # noqa: E402

import synthetic_passages as sp  # noqa: E402
from aba_acquisition import topics  # noqa: E402
from aba_acquisition.qos import EVENT_QOS  # noqa: E402
from crossing_detector.assess import DEFAULT_CONFIG, nominal_gamma  # noqa: E402
from crossing_detector.calibration import Calibration, ReferenceSample  # noqa: E402
from crossing_detector.passage_conv import passage_to_msg  # noqa: E402


def spin_until(node, pred, timeout_s=60.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not pred():
        rclpy.spin_once(node, timeout_sec=0.01)
    if not pred():
        raise TimeoutError('detector_node did not answer in time')


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--n', type=int, default=40, help='passages per window length')
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix='bench_detector_'))
    samples = []
    for i, v in enumerate((20.0, 30.0, 40.0)):
        p = sp.synthetic_passage('nominal', speed_mps=v, seed=i)
        samples.append(ReferenceSample(p.crossing_type, p.direction, p.wheel, v,
                                       nominal_gamma(p.aba, p.sample_rate_hz, DEFAULT_CONFIG, p.impact_index)))
    Calibration.fit(samples, DEFAULT_CONFIG).save(tmp / 'cal.yaml')
    proc = subprocess.Popen(['detector_node', '--ros-args', '-p', f'calibration_file:={tmp / "cal.yaml"}',
                             '-p', f'db_path:={tmp / "health.sqlite"}'],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rclpy.init()
    node = rclpy.create_node('bench_detector_client')
    received: dict[str, float] = {}
    node.create_subscription(CrossingAssessment, topics.ASSESSMENT.name,
                             lambda m: received.setdefault(m.crossing_id, time.perf_counter()), EVENT_QOS)
    pub = node.create_publisher(CrossingPassage, topics.PASSAGE.name, EVENT_QOS)
    try:
        spin_until(node, lambda: pub.get_subscription_count() > 0
                   and node.count_publishers(topics.ASSESSMENT.name) > 0)
        print(f'load average at start: {os.getloadavg()[0]:.2f} (2 cores, shared)')
        print(f'{"window":>14} {"mode":>10} {"n":>4} {"median ms":>10} {"p95 ms":>8} {"max ms":>8} {"passages/s":>11}')
        for window_s in (0.4, 1.0):
            sp.WINDOW_S = window_s
            msgs = [passage_to_msg(sp.synthetic_passage(('nominal', 'type1', 'type2')[i % 3],
                                                        crossing_id=f'w{window_s}-{i}', seed=i,
                                                        stamp_ns=1_700_000_000_000_000_000 + i))
                    for i in range(args.n + 3)]
            for m in msgs[:3]:                       # warm-up (caches, first CWT plans)
                pub.publish(m)
                spin_until(node, lambda m=m: m.crossing_id in received)
            lat = []
            for m in msgs[3:]:
                t0 = time.perf_counter()
                pub.publish(m)
                spin_until(node, lambda m=m: m.crossing_id in received)
                lat.append(received[m.crossing_id] - t0)
            lat_ms = np.array(lat) * 1e3
            n = len(lat_ms)
            print(f'{len(msgs[0].aba):>8} smp {window_s:.1f}s {"sequential":>10} {n:4d} {np.median(lat_ms):10.1f} '
                  f'{np.percentile(lat_ms, 95):8.1f} {lat_ms.max():8.1f} {1e3 / statistics.mean(lat_ms):11.1f}')
            burst = [passage_to_msg(sp.synthetic_passage('nominal', crossing_id=f'b{window_s}-{i}', seed=i,
                                                         stamp_ns=1_800_000_000_000_000_000 + i))
                     for i in range(args.n)]
            t0 = time.perf_counter()
            for m in burst:
                pub.publish(m)
            spin_until(node, lambda: all(m.crossing_id in received for m in burst), timeout_s=300)
            total = max(received[m.crossing_id] for m in burst) - t0
            print(f'{len(burst[0].aba):>8} smp {window_s:.1f}s {"burst":>10} {len(burst):4d} {"":>10} {"":>8} '
                  f'{total * 1e3:8.0f} {len(burst) / total:11.1f}')
        print(f'load average at end: {os.getloadavg()[0]:.2f}')
    finally:
        node.destroy_node()
        rclpy.shutdown()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=15)
    return 0


if __name__ == '__main__':
    sys.exit(main())
