#!/usr/bin/env python3
"""Recording and replay throughput of aba-record / aba-play for 8 x 25.6 kHz ABA channels.

This process publishes `aba_msgs/AbaBlock` (8 channels x 1280 samples = 50 ms, 20 blocks/s of
bag time) plus 50 Hz Tacho on the suite's topics; `aba-record` (a subprocess) records them. It
prints the recorded MB/s, the recorder's CPU % (utime+stime of its process over the run), the
messages dropped (published - in the bag, and the recorder's own count), then the replay rate
of `aba-play --fast` into a subscriber here (x real time) and the ROS-free read+decode rate.

    source tools/env.sh
    python src/aba_acquisition/benchmarks/bench_bag.py [--duration-s 20] [--speedup 1 20]
"""
from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor

from aba_acquisition import bag, topics
from aba_acquisition.channels import Block, ChannelInfo
from aba_acquisition.msg_conv import block_to_msg, stamp_to_ns
from aba_acquisition.qos import STREAM_QOS

RATE_HZ, BLOCK, N_CH = 25600.0, 1280, 8
BLOCK_NS = int(BLOCK / RATE_HZ * 1e9)
CHANNELS = tuple(ChannelInfo(name=f'a{i // 2 + 1}_{"left" if i % 2 == 0 else "right"}_z', axle=i // 2 + 1,
                             side='left' if i % 2 == 0 else 'right') for i in range(N_CH))


def cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def spin_until(executor, predicate, timeout_s):
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
    return predicate()


def record(node, executor, out: Path, duration_s: float, speedup: float) -> dict:
    from aba_msgs.msg import AbaBlock, Tacho
    written = {'n': -1, 'dropped': -1}

    def on_diag(msg):
        for s in msg.status:
            if s.name == 'aba_record: recording':
                values = {kv.key: kv.value for kv in s.values}
                written['n'], written['dropped'] = int(values['written']), int(values['dropped'])
    from diagnostic_msgs.msg import DiagnosticArray
    diag_sub = node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, on_diag, 100)
    pub = node.create_publisher(AbaBlock, topics.ABA_RAW.name, STREAM_QOS)
    tacho_pub = node.create_publisher(Tacho, topics.TACHO.name, STREAM_QOS)
    proc = subprocess.Popen(['aba-record', '-o', str(out), '--topics', topics.ABA_RAW.name, topics.TACHO.name],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if not spin_until(executor, lambda: pub.get_subscription_count() and tacho_pub.get_subscription_count(), 30):
        raise RuntimeError('aba-record did not subscribe')
    rng = np.random.default_rng(0)
    n_blocks = int(duration_s * RATE_HZ / BLOCK)
    t0_ns, published = time.time_ns(), 0
    cpu0, wall0 = cpu_seconds(proc.pid), time.monotonic()
    for i in range(n_blocks):
        # fresh samples per block (repeated blocks would flatter the compression)
        data = rng.normal(0, 30, (N_CH, BLOCK)).astype(np.float32)
        pub.publish(block_to_msg(Block(i, i * BLOCK, RATE_HZ, t0_ns + i * BLOCK_NS, CHANNELS, data)))
        published += 1
        if i % 2 == 0:   # tacho at ~10 Hz of bag time
            tacho_pub.publish(Tacho(pulses=i, speed_mps=30.0))
            published += 1
        due = wall0 + (i + 1) * BLOCK_NS / 1e9 / speedup
        while (left := due - time.monotonic()) > 0:
            executor.spin_once(timeout_sec=left)
    publish_s = time.monotonic() - wall0
    spin_until(executor, lambda: written['n'] >= published, 30)
    wall, cpu = time.monotonic() - wall0, cpu_seconds(proc.pid) - cpu0
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=30)
    node.destroy_subscription(diag_sub)
    node.destroy_publisher(pub)
    node.destroy_publisher(tacho_pub)
    info = bag.bag_info(out)
    in_bag = info.topics[topics.ABA_RAW.bag_name].count + info.topics[topics.TACHO.bag_name].count
    payload_mb = sum(len(m.cdr) for m in bag.read_messages(out, [topics.ABA_RAW.name])) / 1e6
    return {'speedup': speedup, 'wall_s': wall, 'payload_mb_s': payload_mb / publish_s,
            'file_mb': info.size_bytes / 1e6,
            'cpu_pct': 100 * cpu / wall, 'published': published, 'in_bag': in_bag,
            'dropped': published - in_bag, 'recorder_dropped': written['dropped'],
            'bag_s': info.duration_s, 'ratio': info.size_bytes / 1e6 / payload_mb}


def replay(node, executor, path: Path) -> dict:
    from aba_msgs.msg import AbaBlock
    got = []
    sub = node.create_subscription(AbaBlock, topics.ABA_RAW.name, lambda m: got.append(stamp_to_ns(m.header.stamp)),
                                   STREAM_QOS)
    info = bag.bag_info(path)
    expected = info.topics[topics.ABA_RAW.bag_name].count
    proc = subprocess.Popen(['aba-play', str(path), '--fast', '--topics', topics.ABA_RAW.name,
                             '--wait-for-subscribers', '1', '--quiet'],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    spin_until(executor, lambda: got, 60)
    t_first = time.monotonic()
    spin_until(executor, lambda: len(got) >= expected or proc.poll() is not None, 120)
    spin_until(executor, lambda: len(got) >= expected, 2)
    wall = time.monotonic() - t_first
    proc.communicate(timeout=30)
    node.destroy_subscription(sub)
    bag_span_s = (got[-1] - got[0]) / 1e9 if len(got) > 1 else 0.0
    first = next(bag.read_messages(path, [topics.ABA_RAW.name]))
    bag.decode(first.msgtype, first.cdr)   # rosbags generates its decoder on first use
    t = time.monotonic()
    for m in bag.read_messages(path, [topics.ABA_RAW.name]):
        bag.decode(m.msgtype, m.cdr)
    offline = time.monotonic() - t
    return {'received': len(got), 'expected': expected, 'x_real_time': bag_span_s / max(wall, 1e-9),
            'offline_x_real_time': info.duration_s / max(offline, 1e-9), 'in_order': got == sorted(got)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--duration-s', type=float, default=20.0, help='bag time recorded per run [s]')
    ap.add_argument('--speedup', type=float, nargs='+', default=[1.0, 20.0],
                    help='publish at these multiples of real time (1 = the coach\'s rate)')
    args = ap.parse_args()
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('bench_bag', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    tmp = Path(tempfile.mkdtemp(prefix='bench_bag_'))
    print(f'load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    print(f'8 x 25.6 kHz float32 = {N_CH * RATE_HZ * 4 / 1e6:.3f} MB/s of samples; blocks of {BLOCK} samples')
    try:
        bags = []
        for speedup in args.speedup:
            bags.append(tmp / f'rec_{speedup:g}x')
            r = record(node, executor, bags[-1], args.duration_s, speedup)
            print(f'record {r["speedup"]:g}x real time: {r["payload_mb_s"]:.2f} MB/s of AbaBlock payload, '
                  f'recorder CPU {r["cpu_pct"]:.1f} % of one core, dropped {r["dropped"]} '
                  f'(recorder counted {r["recorder_dropped"]}) of {r["published"]} messages, '
                  f'{r["bag_s"]:.1f} s bag -> {r["file_mb"]:.1f} MB on disk (zstd ratio {r["ratio"]:.2f})')
        p = replay(node, executor, bags[0])   # the first speed-up's bag: the longest in bag time
        print(f'replay --fast: {p["received"]}/{p["expected"]} blocks received in order={p["in_order"]}, '
              f'{p["x_real_time"]:.1f}x real time over DDS; read+decode without ROS '
              f'{p["offline_x_real_time"]:.0f}x real time')
        print(f'load average after: {os.getloadavg()[0]:.2f}')
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)


if __name__ == '__main__':
    main()
