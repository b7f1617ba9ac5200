"""ROS-free process supervision for `aba-bringup` (ros2 launch is not installable from PyPI).

Each node runs as its own process in its own session (a signal to its group reaches anything it
starts) with ``PR_SET_PDEATHSIG``: the kernel sends it SIGTERM when the supervisor dies, even by
SIGKILL, so no node is ever left running without its supervisor. A node listed in `respawn` is
restarted when it dies, after `respawn_delay_s`, doubled for every quick death in a row (up to
`respawn_max_delay_s`), like launch's ``respawn``/``respawn_delay``; `required` nodes end the run
when they die for good (launch's ``required``/``on_exit=Shutdown``).
"""
from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from typing import Callable, TextIO

PR_SET_PDEATHSIG = 1     # <linux/prctl.h>
PDEATH_SIGNAL = signal.SIGTERM   # a node stops cleanly on SIGTERM (the recorder closes its bag)

_libc = ctypes.CDLL(None, use_errno=True)


@dataclass
class NodeSpec:
    name: str                   # ROS node name (the key in the parameter YAML)
    executable: str             # command on PATH
    params_file: str            # the bring-up YAML itself, standard ROS 2 parameter format
    finite: bool = False        # may exit 0 by itself (e.g. a bridge at the end of its scenario)
    respawn: bool = False       # restart it when it dies
    extra_args: list[str] = field(default_factory=list)

    def command(self) -> list[str]:
        return [self.executable, *self.extra_args, '--ros-args', '-r', f'__node:={self.name}',
                '--params-file', self.params_file]


@dataclass
class NodeState:
    """What the supervisor knows about one node."""
    spec: NodeSpec
    proc: subprocess.Popen | None = None
    state: str = 'not started'  # running | respawn pending | finished | failed | stopped
    started_at: float = 0.0     # monotonic time of the last start [s]
    restarts: int = 0           # respawns so far
    quick_deaths: int = 0       # deaths in a row, each before the node had been up `stable_s`
    last_exit_code: int | None = None
    respawn_at: float | None = None
    error: str = ''             # why it failed for good (a start that failed, respawns exhausted)

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None and self.state == 'running' else None


@dataclass
class NodeEvent:
    kind: str                   # exited | respawn scheduled | respawned | gave up | finished
    name: str
    code: int | None = None
    pid: int | None = None
    delay_s: float = 0.0
    text: str = ''


class StartError(RuntimeError):
    """A node whose process could not be created (exec failed)."""


def _die_with_parent(parent_pid: int) -> Callable[[], None]:
    def setup() -> None:   # in the child, between fork and exec (after setsid)
        _libc.prctl(PR_SET_PDEATHSIG, int(PDEATH_SIGNAL), 0, 0, 0)
        if os.getppid() != parent_pid:   # the supervisor died before prctl: do not run at all
            os._exit(1)
    return setup


class Supervisor:
    """Starts, watches, respawns and stops the profile's nodes. `step()` is called periodically."""

    def __init__(self, specs: list[NodeSpec], log_dir: str | None = None, required: set[str] | None = None,
                 respawn_delay_s: float = 1.0, respawn_max_delay_s: float = 30.0, respawn_max: int = 5,
                 stable_s: float = 60.0, clock: Callable[[], float] = time.monotonic) -> None:
        self.specs = specs
        self.nodes = {s.name: NodeState(s) for s in specs}
        self.log_dir = log_dir
        self.required = set(required if required is not None else self.nodes)
        self.respawn_delay_s = respawn_delay_s
        self.respawn_max_delay_s = respawn_max_delay_s
        self.respawn_max = respawn_max
        self.stable_s = stable_s     # up this long: the next death counts as the first again
        self.clock = clock
        self.stopping = False
        self._logs: dict[str, TextIO] = {}

    # -- starting --------------------------------------------------------------------------------
    def start_all(self) -> None:
        """Start every node; `StartError` after the first that cannot start (the caller stops the rest)."""
        for spec in self.specs:
            self._start(self.nodes[spec.name])

    def _start(self, node: NodeState) -> None:
        out = None
        if self.log_dir:
            os.makedirs(self.log_dir, exist_ok=True)
            out = self._logs.get(node.spec.name) or open(os.path.join(self.log_dir, f'{node.spec.name}.log'), 'a')
            self._logs[node.spec.name] = out
        try:
            node.proc = subprocess.Popen(node.spec.command(), stdout=out, stderr=subprocess.STDOUT if out else None,
                                         start_new_session=True, preexec_fn=_die_with_parent(os.getpid()))
        except OSError as exc:
            node.state, node.error = 'failed', f'cannot start {node.spec.executable}: {exc.strerror or exc}'
            raise StartError(f'node {node.spec.name}: {node.error}') from None
        node.state, node.started_at, node.respawn_at = 'running', self.clock(), None

    # -- watching --------------------------------------------------------------------------------
    def step(self) -> list[NodeEvent]:
        """Reap the nodes that ended, schedule respawns and start those due; what happened."""
        events: list[NodeEvent] = []
        now = self.clock()
        for node in self.nodes.values():
            if node.state == 'running' and node.proc is not None and node.proc.poll() is not None:
                events += self._ended(node, node.proc.returncode, now)
            elif node.state == 'respawn pending' and not self.stopping and now >= (node.respawn_at or 0.0):
                try:
                    self._start(node)
                except StartError as exc:
                    events.append(NodeEvent('gave up', node.spec.name, text=str(exc)))
                    continue
                node.restarts += 1
                events.append(NodeEvent('respawned', node.spec.name, pid=node.pid))
        return events

    def _ended(self, node: NodeState, code: int, now: float) -> list[NodeEvent]:
        node.last_exit_code = code
        name = node.spec.name
        if self.stopping:
            node.state = 'stopped'
            return []
        if node.spec.finite and code == 0:
            node.state = 'finished'
            return [NodeEvent('finished', name, code)]
        events = [NodeEvent('exited', name, code)]
        if not node.spec.respawn:
            node.state = 'failed'
            return events
        node.quick_deaths = 1 if now - node.started_at >= self.stable_s else node.quick_deaths + 1
        if self.respawn_max and node.quick_deaths > self.respawn_max:
            node.state = 'failed'
            node.error = f'died {node.quick_deaths} times in a row, each within {self.stable_s:g} s of its start'
            return events + [NodeEvent('gave up', name, code, text=node.error)]
        delay_s = min(self.respawn_delay_s * 2 ** (node.quick_deaths - 1), self.respawn_max_delay_s)
        node.state, node.respawn_at = 'respawn pending', now + delay_s
        return events + [NodeEvent('respawn scheduled', name, code, delay_s=delay_s)]

    def failed(self) -> list[NodeState]:
        """Nodes that are down for good (not finished, no respawn coming)."""
        return [n for n in self.nodes.values() if n.state == 'failed']

    def fatal(self) -> list[NodeState]:
        """Failed nodes whose failure ends the run (required ones)."""
        return [n for n in self.failed() if n.spec.name in self.required]

    def finished(self) -> bool:
        """True when every finite node has ended with 0 (the run is over)."""
        finite = [n for n in self.nodes.values() if n.spec.finite]
        return bool(finite) and all(n.state == 'finished' for n in finite)

    def ended_ok(self, name: str) -> bool:
        return self.nodes[name].state == 'finished'

    def pids(self) -> dict[str, int]:
        return {name: n.pid for name, n in self.nodes.items() if n.pid is not None}

    # -- stopping --------------------------------------------------------------------------------
    def stop(self, order: list[str], timeout_s: float = 10.0) -> dict[str, int | None]:
        """Stop the processes one after the other in `order` (the profile's `stop_order`), each
        with SIGINT, then SIGTERM, then SIGKILL after `timeout_s` each: sources first, so every
        node can pass on what it still holds to the ones after it. Exit code per node (None: it
        was not running)."""
        self.stopping = True
        for name in order:
            node = self.nodes[name]
            p = node.proc
            if p is None:
                continue
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
                if p.poll() is not None:
                    break
                try:
                    os.killpg(p.pid, sig)
                except ProcessLookupError:
                    pass
                try:
                    p.wait(timeout_s)
                except subprocess.TimeoutExpired:
                    pass
            if node.state == 'running':
                node.state, node.last_exit_code = 'stopped', p.wait()
        for f in self._logs.values():
            f.close()
        return {name: (n.proc.wait() if n.proc is not None else None) for name, n in self.nodes.items()}
