"""The bring-up profile: the `aba_bringup` entry of a ROS 2 parameter file, read and checked as a
whole before anything starts (ROS-free).

    aba_bringup:
      ros__parameters:
        nodes: [aba_record, localizer_node, detector_node, sim_bridge_node]
        executables: [aba-record, localizer_node, detector_node, sim_bridge_node]   # default: nodes
        finite_nodes: [sim_bridge_node]   # may exit 0 by themselves; then the run is over
        stop_order: [sim_bridge_node, localizer_node, detector_node, aba_record]  # default: reverse
        required: [aba_record, localizer_node]   # default: every node
        respawn: [detector_node]          # restarted when they die (like launch's respawn=True)
        respawn_delay_s: 1.0              # first wait before a restart, doubled per quick death
        respawn_max_delay_s: 30.0         # back-off ceiling
        respawn_max: 5                    # quick deaths in a row before giving up (0: never give up)
        ready_timeout_s: 30.0
        finish_grace_s: 5.0               # after the finite nodes end, time for the rest to drain
"""
from __future__ import annotations

import math
import os
import shutil
from dataclasses import dataclass, field

import yaml

from .supervisor import NodeSpec

KEYS = {'nodes', 'executables', 'finite_nodes', 'stop_order', 'required', 'respawn', 'respawn_delay_s',
        'respawn_max_delay_s', 'respawn_max', 'ready_timeout_s', 'finish_grace_s'}


class ProfileError(ValueError):
    """A profile that cannot be started; the message is one line naming the file and the key."""


@dataclass
class Profile:
    path: str                                   # absolute path of the parameter file
    specs: list[NodeSpec]
    stop_order: list[str]
    required: set[str] = field(default_factory=set)
    respawn_delay_s: float = 1.0
    respawn_max_delay_s: float = 30.0
    respawn_max: int = 5
    ready_timeout_s: float = 30.0
    finish_grace_s: float = 5.0

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.specs]


def _names(path: str, cfg: dict, key: str, nodes: list[str], default: list[str]) -> list[str]:
    value = cfg.get(key, default)
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ProfileError(f'{path}: {key} must be a list of node names, got {value!r}')
    unknown = sorted(set(value) - set(nodes))
    if unknown:
        raise ProfileError(f'{path}: {key} names nodes not in nodes: {", ".join(unknown)}')
    return value


def _number(path: str, cfg: dict, key: str, default: float, minimum: float, strict: bool = False) -> float:
    value = cfg.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value < minimum or (strict and value == minimum):
        raise ProfileError(f'{path}: {key} must be a number {">" if strict else ">="} {minimum:g}, got {value!r}')
    return float(value)


def load_profile(path: str, check_executables: bool = True) -> Profile:
    """Read and check the whole profile; `ProfileError` (one line) on the first problem found.
    With `check_executables` every executable must be on PATH, so a typo fails before any node runs."""
    try:
        with open(path) as f:
            doc = yaml.safe_load(f) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ProfileError(f'{path}: {" ".join(str(exc).split())}') from None
    try:
        cfg = doc['aba_bringup']['ros__parameters']
        nodes = cfg['nodes']
    except (KeyError, TypeError):
        raise ProfileError(f'{path}: no aba_bringup.ros__parameters.nodes list') from None
    if not isinstance(cfg, dict):
        raise ProfileError(f'{path}: aba_bringup.ros__parameters must be a mapping')
    unknown_keys = sorted(set(cfg) - KEYS)
    if unknown_keys:
        raise ProfileError(f'{path}: unknown aba_bringup keys: {", ".join(unknown_keys)} '
                           f'(known: {", ".join(sorted(KEYS))})')
    if not isinstance(nodes, list) or not all(isinstance(n, str) and n for n in nodes):
        raise ProfileError(f'{path}: nodes must be a list of node names, got {nodes!r}')
    if not nodes:
        raise ProfileError(f'{path}: nodes is empty: nothing to start')
    duplicates = sorted({n for n in nodes if nodes.count(n) > 1})
    if duplicates:
        raise ProfileError(f'{path}: nodes named twice: {", ".join(duplicates)}')
    executables = cfg.get('executables', nodes)
    if not isinstance(executables, list) or len(executables) != len(nodes):
        raise ProfileError(f'{path}: executables must list one command per node ({len(nodes)}), got {executables!r}')
    if check_executables:
        missing = [f'{e} (node {n})' for n, e in zip(nodes, executables) if shutil.which(str(e)) is None]
        if missing:
            raise ProfileError(f'{path}: executable not found on PATH: {", ".join(missing)}')
    finite = set(_names(path, cfg, 'finite_nodes', nodes, []))
    stop_order = _names(path, cfg, 'stop_order', nodes, nodes[::-1])
    if sorted(stop_order) != sorted(nodes):
        raise ProfileError(f'{path}: stop_order must list every node once: {stop_order} vs {nodes}')
    respawn = set(_names(path, cfg, 'respawn', nodes, []))
    required = set(_names(path, cfg, 'required', nodes, nodes))
    delay_s = _number(path, cfg, 'respawn_delay_s', 1.0, 0.0)
    max_delay_s = _number(path, cfg, 'respawn_max_delay_s', max(30.0, delay_s), delay_s)
    respawn_max = cfg.get('respawn_max', 5)
    if isinstance(respawn_max, bool) or not isinstance(respawn_max, int) or respawn_max < 0:
        raise ProfileError(f'{path}: respawn_max must be an integer >= 0 (0: no limit), got {respawn_max!r}')
    params = os.path.abspath(path)
    specs = [NodeSpec(n, str(e), params, finite=n in finite, respawn=n in respawn)
             for n, e in zip(nodes, executables)]
    return Profile(params, specs, stop_order, required=required, respawn_delay_s=delay_s,
                   respawn_max_delay_s=max_delay_s, respawn_max=respawn_max,
                   ready_timeout_s=_number(path, cfg, 'ready_timeout_s', 30.0, 0.0, strict=True),
                   finish_grace_s=_number(path, cfg, 'finish_grace_s', 5.0, 0.0))
