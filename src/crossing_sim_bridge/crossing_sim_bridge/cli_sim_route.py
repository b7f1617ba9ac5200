"""`crossing-sim route SCENARIO.yaml --bag OUT.mcap`: a whole route scenario straight to a ROS 2
MCAP bag, without ROS running; the same events, messages and header stamps as `sim_bridge_node`
publishes (the bag's log time is when each reading becomes available)."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .coach_run import CoachRun
from .scenario import load_scenario


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser('route', help='write a route scenario to an MCAP bag (no ROS needed)',
                              description=__doc__)
    p.add_argument('scenario', help='scenario YAML (see config/scenario_example.yaml)')
    p.add_argument('--bag', help='output bag: a .mcap file or a rosbag2 directory (must not exist)')
    p.add_argument('--truth', default='', help='write the truth JSON here')
    p.add_argument('--register', default='', help='write the crossing register CSV here')
    p.add_argument('--geojson', default='', help='write the crossing register as GeoJSON here')
    p.add_argument('--cache-dir', default=None, help='passage cache (default ~/.cache/aba-crossing/passages)')
    p.add_argument('--compression', default='zstd', choices=('zstd', 'lz4', 'none'))
    p.add_argument('--check', action='store_true', help='only validate the scenario and print its plan')
    p.set_defaults(func=run)
    return p


def summary(run: CoachRun) -> str:
    sc = run.sc
    lines = [f'scenario {sc.name}: {sc.run_length_m:.0f} m {sc.direction}, {run.n_samples / run.fs:.1f} s, '
             f'{len(sc.coach.channels)} channels, {run.n_blocks} blocks, {len(sc.crossings)} crossings, '
             f'{len(run.welds)} welds, corner radius {sc.route.corner_radius_m:g} m']
    if sc.reverse_at_m is not None:
        lines.append(f'  reversal at {sc.reverse_at_m:g} m, back to {sc.start_m:g} m')
    for a, b in sc.kinematics.stop_windows_s:
        lines.append(f'  stand-still {a:.1f}-{b:.1f} s')
    for s, d, e, n in sc.gps.jumps:
        lines.append(f'  GPS jump {s:g}-{s + d:g} s by ({e:g}, {n:g}) m')
    for i in run.impacts:
        lines.append(f'  {i.crossing_id} {i.state or "fe"} {i.direction} {i.wheel} axle {i.axle} {i.side}: '
                     f'sample {i.sample_index} ({i.sample_index / run.fs:.3f} s) at {i.s_m:.2f} m, '
                     f'{i.speed_mps * 3.6:.1f} km/h')
    return '\n'.join(lines)


def write_bag(run: CoachRun, path: str, compression: str = 'zstd') -> int:
    """Every event of `run` into a bag at `path`; returns the message count."""
    from aba_acquisition import topics
    from aba_acquisition.bag import BagWriter, run_metadata

    from .sim_msgs import event_to_msg
    sc = run.sc
    streams = {t.name: t for t in topics.SENSOR_STREAMS}
    meta = run_metadata(coach='simulation', run_id=sc.name, parameters={'scenario': sc.source, 'seed': sc.seed})
    with BagWriter(path, metadata=meta, compression=compression) as bag:   # QoS: the topic table's
        for name, t in streams.items():
            bag.add_topic(name, t.msgtype)
        for ev in run.events():
            bag.write(ev.topic, streams[ev.topic].msgtype, event_to_msg(ev), ev.time_ns)
        return bag.message_count


def run(args: argparse.Namespace) -> int:
    if args.bag and Path(args.bag).exists():
        raise ValueError(f'bag {args.bag} exists already; choose a new name')
    scenario = load_scenario(args.scenario)
    t0 = time.monotonic()
    coach_run = CoachRun(scenario, cache_dir=args.cache_dir)
    print(summary(coach_run))
    print(f'planned in {time.monotonic() - t0:.1f} s ({coach_run.passages.synthesized} passages synthesized)')
    coach_run.write_outputs(truth=args.truth, register=args.register, geojson=args.geojson)
    if args.check:
        return 0
    if not args.bag:
        print('crossing-sim route: nothing to do: give --bag OUT (or --check)', file=sys.stderr)
        return 2
    t1 = time.monotonic()
    count = write_bag(coach_run, args.bag, args.compression)
    took = time.monotonic() - t1
    print(f'wrote {count} messages to {args.bag} in {took:.1f} s '
          f'({coach_run.n_samples / coach_run.fs / max(took, 1e-9):.1f} x real time)')
    return 0
