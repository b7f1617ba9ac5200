"""ROS-free process supervision for `aba-bringup` (ros2 launch is not installable from PyPI).

Starts each node as its own process, forwards SIGINT/SIGTERM, and reports which process died.
"""
from __future__ import annotations

import os
import signal
import subprocess
from dataclasses import dataclass, field


@dataclass
class NodeSpec:
    name: str                   # ROS node name (the key in the parameter YAML)
    executable: str             # command on PATH
    params_file: str            # the bring-up YAML itself, standard ROS 2 parameter format
    finite: bool = False        # may exit 0 by itself (e.g. a bridge at the end of its scenario)
    extra_args: list[str] = field(default_factory=list)

    def command(self) -> list[str]:
        return [self.executable, *self.extra_args, '--ros-args', '-r', f'__node:={self.name}',
                '--params-file', self.params_file]


class ProcessGroup:
    """The running nodes; each in its own process group so a signal reaches its children too."""

    def __init__(self, specs: list[NodeSpec], log_dir: str | None = None) -> None:
        self.specs = specs
        self.log_dir = log_dir
        self.procs: dict[str, subprocess.Popen] = {}

    def start(self) -> None:
        for spec in self.specs:
            out = None
            if self.log_dir:
                os.makedirs(self.log_dir, exist_ok=True)
                out = open(os.path.join(self.log_dir, f'{spec.name}.log'), 'w')
            self.procs[spec.name] = subprocess.Popen(spec.command(), stdout=out, stderr=subprocess.STDOUT if out else None,
                                                     start_new_session=True)

    def poll(self) -> list[tuple[str, int]]:
        """(name, return code) of every process that has ended."""
        return [(name, p.returncode) for name, p in self.procs.items() if p.poll() is not None]

    def failures(self) -> list[tuple[str, int]]:
        finite = {s.name for s in self.specs if s.finite}
        return [(n, rc) for n, rc in self.poll() if rc != 0 or n not in finite]

    def finished(self) -> bool:
        """True when every finite node has ended with 0 (the run is over)."""
        finite = [s.name for s in self.specs if s.finite]
        return bool(finite) and all(self.procs[n].poll() == 0 for n in finite)

    def stop(self, order: list[str], timeout_s: float = 10.0) -> dict[str, int]:
        """Stop the processes one after the other in `order` (the profile's `stop_order`), each
        with SIGINT, then SIGTERM, then SIGKILL after `timeout_s` each: sources first, so every
        node can pass on what it still holds to the ones after it."""
        for name in order:
            p = self.procs[name]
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
        return {name: p.wait() for name, p in self.procs.items()}
