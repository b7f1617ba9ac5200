"""`aba-bringup PROFILE.yaml`: start a profile of the suite's nodes as separate processes.

The profile is a standard ROS 2 parameter file (it works as is with `--ros-args --params-file`);
its `aba_bringup` entry lists what to start:

    aba_bringup:
      ros__parameters:
        nodes: [sim_bridge_node, localizer_node, detector_node, aba_record]
        executables: [sim_bridge_node, localizer_node, detector_node, aba-record]
        finite_nodes: [sim_bridge_node]   # may exit 0 by themselves; then the run is over
        stop_order: [sim_bridge_node, localizer_node, detector_node, aba_record]
        ready_timeout_s: 30.0
        finish_grace_s: 5.0               # after the finite nodes end, time for the rest to drain

Every node gets `--ros-args -r __node:=<name> --params-file PROFILE.yaml`. The tool waits until
every node is on the ROS graph, forwards SIGINT/SIGTERM, stops all nodes when a finite node has
finished, and exits non-zero naming the node when one dies or does not come up. Nodes are
stopped one at a time in `stop_order` (default: the reverse of `nodes`), sources first, so what
a node flushes on its way out (the localizer's last passages) reaches the nodes after it.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import time

import yaml

from .supervisor import NodeSpec, ProcessGroup


def load_profile(path: str) -> tuple[list[NodeSpec], list[str], float, float]:
    with open(path) as f:
        doc = yaml.safe_load(f) or {}
    try:
        cfg = doc['aba_bringup']['ros__parameters']
        nodes = list(cfg['nodes'])
    except (KeyError, TypeError):
        raise ValueError(f'{path}: no aba_bringup.ros__parameters.nodes list') from None
    executables = list(cfg.get('executables', nodes))
    if len(executables) != len(nodes):
        raise ValueError(f'{path}: executables has {len(executables)} entries, nodes {len(nodes)}')
    finite = set(cfg.get('finite_nodes', []))
    unknown = finite - set(nodes)
    if unknown:
        raise ValueError(f'{path}: finite_nodes not in nodes: {sorted(unknown)}')
    stop_order = list(cfg.get('stop_order', nodes[::-1]))
    if sorted(stop_order) != sorted(nodes):
        raise ValueError(f'{path}: stop_order must list every node once: {stop_order} vs {nodes}')
    timeout_s = float(cfg.get('ready_timeout_s', 30.0))
    grace_s = float(cfg.get('finish_grace_s', 5.0))
    params = os.path.abspath(path)
    specs = [NodeSpec(n, e, params, finite=n in finite) for n, e in zip(nodes, executables)]
    return specs, stop_order, timeout_s, grace_s


def wait_ready(group: ProcessGroup, names: list[str], timeout_s: float) -> list[str]:
    """Names of the nodes not on the ROS graph after `timeout_s` (empty when all are up)."""
    import rclpy
    rclpy.init(args=[])
    try:
        probe = rclpy.create_node('aba_bringup_probe')
        deadline = time.monotonic() + timeout_s
        missing = list(names)
        while time.monotonic() < deadline:
            up = set(probe.get_node_names())
            missing = [n for n in names if n not in up and not _ended_ok(group, n)]
            if not missing or group.failures():
                break
            rclpy.spin_once(probe, timeout_sec=0.2)
        probe.destroy_node()
        return missing
    finally:
        rclpy.shutdown()


def _ended_ok(group: ProcessGroup, name: str) -> bool:
    return group.procs[name].poll() == 0 and any(s.name == name and s.finite for s in group.specs)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='aba-bringup', description=__doc__.split('\n\n')[0])
    parser.add_argument('profile', help='bring-up YAML (ROS 2 parameter format)')
    parser.add_argument('--log-dir', help='write each node\'s output to LOG_DIR/<node>.log')
    args = parser.parse_args(argv)
    try:
        specs, stop_order, ready_timeout_s, grace_s = load_profile(args.profile)
    except (OSError, ValueError, yaml.YAMLError) as exc:
        print(f'aba-bringup: error: {exc}', file=sys.stderr)
        return 2

    group = ProcessGroup(specs, args.log_dir)
    stop_requested = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda s, _f: stop_requested.append(s))
    group.start()
    names = [s.name for s in specs]
    print(f'aba-bringup: started {", ".join(names)}', flush=True)
    missing = wait_ready(group, names, ready_timeout_s)
    rc = 0
    if not group.failures() and missing:
        print(f'aba-bringup: error: not up after {ready_timeout_s:g} s: {", ".join(missing)}', file=sys.stderr)
        rc = 1
    elif not group.failures():
        print('aba-bringup: all nodes up', flush=True)
    while not rc and not stop_requested:
        if group.finished():
            print(f'aba-bringup: run finished; stopping the other nodes in {grace_s:g} s', flush=True)
            deadline = time.monotonic() + grace_s
            while time.monotonic() < deadline and not stop_requested and not group.failures():
                time.sleep(0.1)
            break
        if group.failures():
            break
        time.sleep(0.1)
    for name, code in group.failures():
        print(f'aba-bringup: error: node {name} exited with code {code}', file=sys.stderr)
        rc = 1
    codes = group.stop(stop_order)
    print('aba-bringup: stopped (' + ', '.join(f'{n}={c}' for n, c in codes.items()) + ')', flush=True)
    return rc


if __name__ == '__main__':
    sys.exit(main())
