"""How fast the simulation bridge runs, in x real time, for the scenario's channels (8 in the
shipped scenarios):

1. the ROS-free generator alone (`CoachRun.events`: vibration, welds, crossings, GPS, tacho),
2. generator + messages + MCAP bag (`crossing-sim route --bag`),
3. live: `sim_bridge_node` in fast mode (`rate: 0`, `max_rate: 0` = unlimited, back-pressure on)
   to a subscriber of all four topics in this process, timed from the first to the last block.

Passages are synthesized (or taken from the cache) before timing starts.

    python src/crossing_sim_bridge/benchmarks/bench_bridge.py [--scenario S.yaml] [--repeat 2]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import tempfile
import time
from pathlib import Path

CONFIG = Path(__file__).resolve().parents[1] / 'config'


def bench_generator(run) -> float:
    t0 = time.perf_counter()
    for _ in run.events():
        pass
    return time.perf_counter() - t0


def bench_bag(run) -> float:
    from crossing_sim_bridge.cli_sim_route import write_bag
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        write_bag(run, str(Path(d) / 'bench.mcap'))
        return time.perf_counter() - t0


def bench_live(scenario: Path, n_blocks: int, cache_dir: str) -> tuple[float, bool]:
    import rclpy
    from rclpy.node import Node

    from aba_acquisition import topics
    from aba_acquisition.qos import STREAM_QOS
    from aba_msgs.msg import AbaBlock, Tacho
    from geometry_msgs.msg import TwistStamped
    from sensor_msgs.msg import NavSatFix

    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(80 + os.getpid() % 20))
    rclpy.init()
    node = Node('bench_bridge_sub')
    times: list[float] = []
    seqs: list[int] = []

    def on_block(msg) -> None:
        times.append(time.perf_counter())
        seqs.append(msg.sequence)
    node.create_subscription(AbaBlock, topics.ABA_RAW.name, on_block, STREAM_QOS)
    for typ, topic in ((NavSatFix, topics.GPS_FIX), (TwistStamped, topics.GPS_VEL), (Tacho, topics.TACHO)):
        node.create_subscription(typ, topic.name, lambda m: None, STREAM_QOS)
    proc = subprocess.Popen(['sim_bridge_node', '--ros-args', '-p', f'scenario:={scenario}', '-p', 'rate:=0.0',
                             '-p', 'max_rate:=0.0', '-p', f'cache_dir:={cache_dir}'],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 600
    try:
        while len(times) < n_blocks and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        proc.wait(timeout=30) if len(times) >= n_blocks else proc.kill()
        node.destroy_node()
        rclpy.shutdown()
    return times[-1] - times[0], seqs == list(range(n_blocks))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--scenario', type=Path, default=CONFIG / 'scenario_short.yaml')
    ap.add_argument('--repeat', type=int, default=2)
    ap.add_argument('--cache-dir', default='/tmp/aba-crossing-test-passages')
    args = ap.parse_args()

    from crossing_sim_bridge.coach_run import CoachRun
    from crossing_sim_bridge.scenario import load_scenario
    sc = load_scenario(args.scenario)
    run = CoachRun(sc, cache_dir=args.cache_dir)
    sim_s = run.n_samples / run.fs
    print(f'scenario {sc.name}: {sim_s:.1f} s simulated, {len(sc.coach.channels)} channels x '
          f'{sc.sample_rate_hz:g} Hz, blocks of {sc.block_samples}, {run.n_blocks} blocks; '
          f'load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    for name, fn in (('generator only', lambda: bench_generator(run)),
                     ('generator + MCAP bag', lambda: bench_bag(run))):
        best = min(fn() for _ in range(args.repeat))
        print(f'{name:28s} {best:6.2f} s  -> {sim_s / best:6.1f} x real time')
    best_live = None
    for _ in range(args.repeat):
        took, complete = bench_live(args.scenario, run.n_blocks, args.cache_dir)
        if not complete:
            print(f'live: the {run.n_blocks} blocks did not all arrive in order')
            continue
        best_live = took if best_live is None else min(best_live, took)
    if best_live is not None:
        span = (run.n_blocks - 1) * sc.block_samples / sc.sample_rate_hz
        print(f'{"live, fast mode, 1 sub":28s} {best_live:6.2f} s  -> {span / best_live:6.1f} x real time '
              f'(all {run.n_blocks} blocks received in order)')
    print(f'load average after: {os.getloadavg()[0]:.2f}')


if __name__ == '__main__':
    main()
