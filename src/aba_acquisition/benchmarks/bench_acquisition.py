#!/usr/bin/env python3
"""Throughput of accelerometer_node (simulated source) to a subscriber in another process.

Runs `accelerometer_node` as a subprocess (it starts when this subscriber has matched, so the
first block counts) for a fixed time and prints: channels, sample rate, blocks published and
received, samples lost (from gaps in sequence / first_sample_index and blocks published but
never received), late blocks, receive latency, and the CPU % of each process. `--sweep` repeats
the run for growing channel counts and prints the largest one with zero loss.

    source tools/env.sh
    python src/aba_acquisition/benchmarks/bench_acquisition.py --duration-s 300 --channels 8
    python src/aba_acquisition/benchmarks/bench_acquisition.py --sweep --sweep-duration-s 30

Isolation: localhost-only discovery and a domain id of its own (docs/design.md).
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import signal
import subprocess
import sys
import time

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(40 + os.getpid() % 50))

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from aba_msgs.msg import AbaBlock  # noqa: E402
from aba_acquisition import topics  # noqa: E402
from aba_acquisition.msg_conv import stamp_to_ns  # noqa: E402
from aba_acquisition.qos import STREAM_QOS  # noqa: E402

SIDES, AXES = ('left', 'right'), ('vertical', 'longitudinal')


def channel_params(n: int) -> list[str]:
    """ROS -p arguments for n channels: 2 axles x 2 sides, vertical first, then longitudinal."""
    names = [f'c{i:03d}' for i in range(n)]
    axles = [1 + (i // 2) % 2 for i in range(n)]
    sides = [SIDES[i % 2] for i in range(n)]
    axes = [AXES[(i // 4) % 2] for i in range(n)]
    offsets = [1.25 if a == 1 else -1.25 for a in axles]

    def lst(values):
        return '[' + ','.join(str(v) for v in values) + ']'
    return ['-p', f'channel_names:={lst(names)}', '-p', f'channel_axles:={lst(axles)}',
            '-p', f'channel_sides:={lst(sides)}', '-p', f'channel_axes:={lst(axes)}',
            '-p', f'channel_offsets_from_gps_m:={lst(offsets)}',
            '-p', f'channel_ranges_mps2:={lst([500.0] * n)}']


def proc_cpu_s(pid: int) -> float:
    """utime + stime of a process from /proc [s]."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def load_average() -> str:
    return ' '.join(f'{v:.2f}' for v in os.getloadavg())


def run(channels: int, duration_s: float, sample_rate_hz: float, block_samples: int) -> dict:
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node(f'bench_acquisition_sub_{os.getpid()}', context=ctx)
    seqs: list[int] = []
    gaps = {'samples': 0, 'blocks': 0, 'bad_size': 0}
    last = {'seq': None, 'end': None}
    latencies = np.zeros(int(duration_s * sample_rate_hz / block_samples * 1.2) + 100)
    n_lat = 0

    def on_block(msg: AbaBlock) -> None:
        nonlocal n_lat
        now = time.time_ns()
        seq, first, n = int(msg.sequence), int(msg.first_sample_index), int(msg.samples_per_channel)
        if len(msg.data) != n * len(msg.channels):
            gaps['bad_size'] += 1
        if last['seq'] is not None:
            gaps['blocks'] += seq - last['seq'] - 1
            gaps['samples'] += first - last['end']
        last['seq'], last['end'] = seq, first + n
        seqs.append(seq)
        end_ns = stamp_to_ns(msg.header.stamp) + n * 1e9 / msg.sample_rate_hz
        if n_lat < latencies.size:
            latencies[n_lat] = (now - end_ns) / 1e6
            n_lat += 1

    node.create_subscription(AbaBlock, topics.ABA_RAW.name, on_block, STREAM_QOS)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    cmd = ['accelerometer_node', '--ros-args', '-p', 'source:=simulated', '-p', 'wait_for_subscribers:=1',
           '-p', f'sample_rate_hz:={sample_rate_hz}', '-p', f'block_samples:={block_samples}',
           *channel_params(channels)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    self_cpu0 = sum(resource.getrusage(resource.RUSAGE_SELF)[:2])
    while not seqs:                                 # wait for the first block (start-up, discovery)
        executor.spin_once(timeout_sec=0.1)
        if proc.poll() is not None:
            raise SystemExit(f'accelerometer_node exited: {proc.stderr.read()}')
    t0 = time.monotonic()
    node_cpu0, self_cpu0 = proc_cpu_s(proc.pid), sum(resource.getrusage(resource.RUSAGE_SELF)[:2])
    while time.monotonic() - t0 < duration_s:
        executor.spin_once(timeout_sec=0.1)
    wall = time.monotonic() - t0
    node_cpu = proc_cpu_s(proc.pid) - node_cpu0
    self_cpu = sum(resource.getrusage(resource.RUSAGE_SELF)[:2]) - self_cpu0
    proc.send_signal(signal.SIGINT)
    tail_end = time.monotonic() + 3.0               # blocks still in flight
    while proc.poll() is None or time.monotonic() < tail_end:
        executor.spin_once(timeout_sec=0.05)
        if proc.poll() is not None and time.monotonic() > tail_end - 2.0:
            break
    err = proc.stderr.read()
    m = re.search(r'stopped: (\d+) blocks published, (\d+) late, (\d+) lost \((\d+) samples\)', err)
    published = int(m.group(1)) + int(m.group(3)) if m else None   # lost ones have sequence numbers too
    late = int(m.group(2)) if m else None
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    received = len(seqs)
    missing_tail = (published - 1 - last['seq']) if (published is not None and last['seq'] is not None) else 0
    lost_samples = gaps['samples'] + max(missing_tail, 0) * block_samples
    lat = latencies[:n_lat]
    return {'channels': channels, 'sample_rate_hz': sample_rate_hz, 'block_samples': block_samples,
            'duration_s': wall, 'blocks_published': published, 'blocks_received': received,
            'first_sequence': seqs[0] if seqs else None, 'sequence_gaps': gaps['blocks'],
            'samples_lost': lost_samples, 'late_blocks': late, 'bad_size': gaps['bad_size'],
            'latency_ms_median': float(np.median(lat)) if lat.size else float('nan'),
            'latency_ms_p99': float(np.percentile(lat, 99)) if lat.size else float('nan'),
            'latency_ms_max': float(lat.max()) if lat.size else float('nan'),
            'cpu_node_pct': 100 * node_cpu / wall, 'cpu_subscriber_pct': 100 * self_cpu / wall,
            'node_exit': proc.returncode, 'load_average': load_average()}


def report(r: dict) -> None:
    print(f"channels {r['channels']}  sample rate {r['sample_rate_hz']:g} Hz  block {r['block_samples']} samples  "
          f"duration {r['duration_s']:.1f} s")
    print(f"  blocks published {r['blocks_published']}  received {r['blocks_received']} "
          f"(from sequence {r['first_sequence']})  sequence gaps {r['sequence_gaps']}  "
          f"samples lost {r['samples_lost']}  late blocks {r['late_blocks']}")
    print(f"  latency block end -> subscriber: median {r['latency_ms_median']:.1f} ms  "
          f"p99 {r['latency_ms_p99']:.1f} ms  max {r['latency_ms_max']:.1f} ms")
    print(f"  CPU: node {r['cpu_node_pct']:.1f} %  subscriber {r['cpu_subscriber_pct']:.1f} %  "
          f"(load average {r['load_average']}, {os.cpu_count()} cores)", flush=True)


def zero_loss(r: dict) -> bool:
    return (r['samples_lost'] == 0 and r['blocks_published'] is not None
            and r['blocks_received'] + r['first_sequence'] >= r['blocks_published'] and r['bad_size'] == 0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--duration-s', type=float, default=300.0)
    ap.add_argument('--channels', type=int, default=8)
    ap.add_argument('--sample-rate-hz', type=float, default=25600.0)
    ap.add_argument('--block-samples', type=int, default=1280)
    ap.add_argument('--sweep', action='store_true', help='also find the largest channel count with zero loss')
    ap.add_argument('--sweep-channels', type=int, nargs='+', default=[8, 16, 32, 64, 96, 128, 192, 256])
    ap.add_argument('--sweep-duration-s', type=float, default=30.0)
    args = ap.parse_args(argv)
    r = run(args.channels, args.duration_s, args.sample_rate_hz, args.block_samples)
    report(r)
    ok = zero_loss(r)
    print(f"  zero loss: {'yes' if ok else 'NO'}")
    if args.sweep:
        best = None
        for n in args.sweep_channels:
            rs = run(n, args.sweep_duration_s, args.sample_rate_hz, args.block_samples)
            report(rs)
            if not zero_loss(rs):
                print(f'  -> loss at {n} channels')
                break
            best = n
        print(f'largest channel count with zero loss ({args.sweep_duration_s:g} s runs): {best}')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
