#!/usr/bin/env python3
"""Make `bags/sample_synthetic`: ~5 s of synthetic AbaBlock + Tacho + NavSatFix recorded by aba-record.

This process publishes, at real time, on the suite's topics:
- `aba/raw`: 4 vertical axle-box channels (axles 1-2, left/right) at 25.6 kHz in 50 ms blocks:
  broadband noise plus, at 2.5 s, a decaying impact with 300 Hz and 550 Hz components (the two
  SAWP bands of thesis 5.2.1), stronger on the left (crossing-nose) side;
- `tacho`: 50 Hz, 100 pulses/rev, 0.92 m wheels at 30 m/s;
- `gps/fix`: 10 Hz, moving north-east along a straight line at 30 m/s.
`aba-record` (a subprocess) records them; the bag is then checked with `aba_acquisition.bag`.
It is a file-format sample, not a physical model (the simulation bridge makes those).

    source tools/env.sh && python tools/make_sample_bag.py [-o bags/sample_synthetic]
"""
from __future__ import annotations

import argparse
import math
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor

from aba_acquisition import bag, topics
from aba_acquisition.channels import Block, ChannelInfo
from aba_acquisition.msg_conv import block_to_msg, fix_to_msg, tacho_to_msg
from aba_acquisition.qos import qos_of
from aba_acquisition.tacho import DIRECTION_FORWARD, TachoReading

RATE_HZ, BLOCK = 25600.0, 1280
SPEED_MPS, WHEEL_D_M, PPR = 30.0, 0.92, 100
LAT0, LON0 = 52.0100, 4.3600
CHANNELS = tuple(ChannelInfo(name=f'a{axle}_{side}_z', axle=axle, side=side, offset_from_gps_m=-8.0 - 2.5 * axle)
                 for axle in (1, 2) for side in ('left', 'right'))


def aba_samples(rng, first_index: int) -> np.ndarray:
    """(4, BLOCK) accelerations: noise + an impact at 2.5 s (left side 3x stronger) [m/s^2]."""
    t = (first_index + np.arange(BLOCK)) / RATE_HZ
    data = rng.normal(0.0, 5.0, (len(CHANNELS), BLOCK))
    for c, ch in enumerate(CHANNELS):
        t_impact = 2.5 + (ch.axle - 1) * 2.5 / SPEED_MPS   # the rear axle passes 2.5 m later
        dt = t - t_impact
        gain = 3.0 if ch.side == 'left' else 1.0
        hit = dt >= 0
        data[c, hit] += gain * np.exp(-dt[hit] / 0.02) * (
            60 * np.sin(2 * math.pi * 300 * dt[hit]) + 40 * np.sin(2 * math.pi * 550 * dt[hit]))
    return data.astype(np.float32)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('-o', '--output', default=str(Path(__file__).resolve().parents[1] / 'bags' / 'sample_synthetic'))
    ap.add_argument('--duration-s', type=float, default=5.0)
    args = ap.parse_args()
    out = Path(args.output)
    if out.exists():
        shutil.rmtree(out)
    from aba_msgs.msg import AbaBlock, Tacho
    from sensor_msgs.msg import NavSatFix

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('make_sample_bag', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    recorded = (topics.ABA_RAW, topics.TACHO, topics.GPS_FIX)
    pubs = {t.name: node.create_publisher(cls, t.name, qos_of(t))
            for cls, t in zip((AbaBlock, Tacho, NavSatFix), recorded)}
    proc = subprocess.Popen(['aba-record', '-o', str(out), '--topics', *pubs, topics.DIAGNOSTICS.name,
                             '--coach', 'synthetic', '--run-id', 'sample_synthetic'])
    deadline = time.monotonic() + 30
    while not all(p.get_subscription_count() for p in pubs.values()):
        if time.monotonic() > deadline:
            raise SystemExit('aba-record did not subscribe within 30 s')
        executor.spin_once(timeout_sec=0.05)
    rng = np.random.default_rng(20241213)
    t0_ns, wall0 = time.time_ns(), time.monotonic()
    n_ticks = int(args.duration_s * 100)   # 10 ms ticks: blocks every 5, tacho every 2, GPS every 10
    metres_per_pulse = math.pi * WHEEL_D_M / PPR
    for k in range(n_ticks):
        t_s = k / 100
        stamp_ns = t0_ns + k * 10_000_000
        if k % 5 == 0:
            i = k // 5
            block = Block(i, i * BLOCK, RATE_HZ, t0_ns + k * 10_000_000, CHANNELS, aba_samples(rng, i * BLOCK))
            pubs[topics.ABA_RAW.name].publish(block_to_msg(block))
        if k % 2 == 0:
            pulses = int(SPEED_MPS * t_s / metres_per_pulse)
            reading = TachoReading(stamp_ns, pulses, pulses * metres_per_pulse, SPEED_MPS, DIRECTION_FORWARD)
            pubs[topics.TACHO.name].publish(tacho_to_msg(reading, PPR, WHEEL_D_M))
        if k % 10 == 0:
            d_m = SPEED_MPS * t_s / math.sqrt(2)
            fix = fix_to_msg(stamp_ns, LAT0 + d_m / 111_320.0, LON0 + d_m / (111_320.0 * math.cos(math.radians(LAT0))),
                             5.0, (4.0, 4.0, 9.0), NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN)
            pubs[topics.GPS_FIX.name].publish(fix)
        while (left := wall0 + (k + 1) / 100 - time.monotonic()) > 0:
            executor.spin_once(timeout_sec=left)
    for _ in range(30):   # let the recorder take the last messages (its writer is asynchronous)
        executor.spin_once(timeout_sec=0.05)
    proc.send_signal(signal.SIGINT)
    proc.wait(30)
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=ctx)
    info = bag.bag_info(out)
    print(info.summary())
    expected = {topics.ABA_RAW.bag_name: n_ticks // 5, topics.TACHO.bag_name: n_ticks // 2,
                topics.GPS_FIX.bag_name: n_ticks // 10}
    got = {t: info.topics[t].count if t in info.topics else 0 for t in expected}
    if got != expected or info.truncated_files:
        print(f'incomplete sample bag: {got} != {expected}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
