"""`aba-bringup PROFILE.yaml`: start a profile of the suite's nodes as separate processes.

The profile is a standard ROS 2 parameter file (it works as is with `--ros-args --params-file`);
its `aba_bringup` entry lists what to start and how to supervise it (`aba_bringup.profile`).

The whole profile is checked first (every executable on PATH, every name known): a bad profile is
one line on stderr, exit 2, and nothing is started. Every node gets `--ros-args -r
__node:=<name> --params-file PROFILE.yaml`. The tool waits until every node is on the ROS graph,
forwards SIGINT/SIGTERM, restarts the `respawn` nodes that die, stops all nodes when a finite node
has finished or a `required` node is down for good, and exits non-zero naming every node that
failed. Nodes are stopped one at a time in `stop_order`, sources first, so what a node flushes on
its way out (the localizer's last passages) reaches the nodes after it. No node outlives the
tool, even when it is SIGKILLed (`supervisor`). Node `aba_bringup` publishes one status per node
on `/diagnostics` ("aba_bringup: <node>": state, pid, restarts, last exit code). Under systemd
(`Type=notify`, see `aba-service`) it reports READY=1 once every node is up and WATCHDOG=1 while
it supervises.
"""
from __future__ import annotations

import argparse
import signal
import sys
import time

from .profile import Profile, ProfileError, load_profile
from .sd_notify import Notifier
from .supervisor import NodeEvent, NodeState, StartError, Supervisor

POLL_S = 0.1                  # supervision period [s]
WATCHDOG_DEFAULT_S = 10.0     # WATCHDOG=1 period when systemd gives no $WATCHDOG_USEC [s]


def say(text: str, error: bool = False) -> None:
    print(f'aba-bringup: {"error: " if error else ""}{text}', file=sys.stderr if error else sys.stdout, flush=True)


def describe(event: NodeEvent) -> tuple[str, bool]:
    """One console line per supervision event; True when it is an error."""
    if event.kind == 'exited':
        return f'node {event.name} exited with code {event.code}', event.code != 0
    if event.kind == 'respawn scheduled':
        return f'respawning {event.name} in {event.delay_s:g} s', False
    if event.kind == 'respawned':
        return f'respawned {event.name} (pid {event.pid})', False
    if event.kind == 'gave up':
        return f'node {event.name}: not respawned any more: {event.text}', True
    return f'node {event.name} finished', False


def node_status(node: NodeState, now_s: float) -> tuple[int, str, dict]:
    """(level, message, values) of one node for /diagnostics: OK running, WARN while a respawn is
    pending, ERROR down for good."""
    from aba_acquisition.diagnostics import ERROR, OK, WARN
    values = {'state': node.state, 'pid': node.pid or '', 'executable': node.spec.executable,
              'restarts': node.restarts, 'last_exit_code': '' if node.last_exit_code is None else node.last_exit_code,
              'respawn': node.spec.respawn, 'uptime_s': round(now_s - node.started_at, 1) if node.pid else 0.0}
    if node.state == 'running':
        return OK, f'running, restarted {node.restarts} times' if node.restarts else 'running', values
    if node.state == 'respawn pending':
        return (WARN, f'exited with code {node.last_exit_code}, respawn pending (restarted {node.restarts} times)',
                values)
    if node.state == 'finished':
        return OK, 'finished', values
    return ERROR, node.error or f'exited with code {node.last_exit_code}', values


class Bringup:
    """The ROS side: node `aba_bringup` that watches the graph and publishes the nodes' statuses."""

    def __init__(self, sup: Supervisor) -> None:
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        from aba_acquisition.diagnostics import Diagnostics
        self.rclpy = rclpy
        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('aba_bringup')
        self.diag = Diagnostics(self.node, hardware_id='aba-bringup')
        for name, state in sup.nodes.items():
            self.diag.add_task(name, lambda s=state: node_status(s, time.monotonic()))

    def spin(self, timeout_s: float) -> None:
        self.rclpy.spin_once(self.node, timeout_sec=timeout_s)

    def on_graph(self) -> set[str]:
        return set(self.node.get_node_names())

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


class Run:
    """The supervision loop of one bring-up."""

    def __init__(self, profile: Profile, sup: Supervisor, ros: Bringup, notifier: Notifier) -> None:
        self.profile, self.sup, self.ros, self.notifier = profile, sup, ros, notifier
        self.stop_requested: list[int] = []
        self._next_watchdog = 0.0
        self._watchdog_s = notifier.watchdog_interval_s or WATCHDOG_DEFAULT_S
        self.errors: list[str] = []

    def tick(self) -> None:
        self.ros.spin(POLL_S)
        events = self.sup.step()
        for ev in events:
            text, error = describe(ev)
            say(text, error)
            self.notifier.status(text)      # systemctl status shows the last supervision event
            if error:
                self.errors.append(text)
        if events:
            self.ros.diag.update()    # say it on /diagnostics now, not only at the next period
        now = time.monotonic()
        if now >= self._next_watchdog:
            self.notifier.watchdog()
            self._next_watchdog = now + self._watchdog_s

    def wait_ready(self) -> list[str]:
        """Names of the nodes not on the ROS graph after the ready timeout (empty when all are up)."""
        deadline = time.monotonic() + self.profile.ready_timeout_s
        missing = self.profile.names
        while time.monotonic() < deadline and not self.stop_requested and not self.sup.fatal():
            up = self.ros.on_graph()
            missing = [n for n in self.profile.names if n not in up and not self.sup.ended_ok(n)]
            if not missing:
                break
            self.tick()
        return missing

    def supervise(self) -> None:
        while not self.stop_requested and not self.sup.fatal():
            if self.sup.finished():
                grace_s = self.profile.finish_grace_s
                say(f'run finished; stopping the other nodes in {grace_s:g} s')
                deadline = time.monotonic() + grace_s
                while time.monotonic() < deadline and not self.stop_requested and not self.sup.fatal():
                    self.tick()
                return
            self.tick()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='aba-bringup', description=__doc__.split('\n\n')[0])
    parser.add_argument('profile', help='bring-up YAML (ROS 2 parameter format)')
    parser.add_argument('--log-dir', help='write each node\'s output to LOG_DIR/<node>.log')
    args = parser.parse_args(argv)
    try:
        profile = load_profile(args.profile)
    except ProfileError as exc:
        say(str(exc), error=True)
        return 2

    sup = Supervisor(profile.specs, args.log_dir, required=profile.required,
                     respawn_delay_s=profile.respawn_delay_s, respawn_max_delay_s=profile.respawn_max_delay_s,
                     respawn_max=profile.respawn_max)
    stop_requested: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda s, _f: stop_requested.append(s))
    notifier = Notifier()
    rc = 0
    ros = None
    try:
        sup.start_all()
        say('started ' + ', '.join(f'{n} (pid {p})' for n, p in sup.pids().items()))
        ros = Bringup(sup)
        run = Run(profile, sup, ros, notifier)
        run.stop_requested = stop_requested
        missing = run.wait_ready()
        if missing and not sup.fatal() and not stop_requested:
            say(f'not up after {profile.ready_timeout_s:g} s: {", ".join(missing)}', error=True)
            rc = 1
        elif not sup.fatal() and not stop_requested:
            say('all nodes up')
            notifier.ready(f'{len(profile.specs)} nodes up')
            run.supervise()
        for node in sup.failed():
            rc = 1
            if node.spec.name in sup.required:
                say(f'required node {node.spec.name} is down ({node.error or f"exit code {node.last_exit_code}"}); '
                    'ending the run', error=True)
    except StartError as exc:
        say(str(exc), error=True)
        rc = 1
    finally:
        notifier.stopping()
        codes = sup.stop(profile.stop_order)
        say('stopped (' + ', '.join(f'{n}={c}' for n, c in codes.items() if c is not None) + ')')
        if ros is not None:
            ros.close()
    return rc


if __name__ == '__main__':
    sys.exit(main())
