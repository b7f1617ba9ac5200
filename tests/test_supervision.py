"""Issues 17 and 20.1: aba-bringup supervises like launch (respawn, required), leaves no process
behind (a failed start, its own SIGKILL) and reports readiness to systemd; real nodes, real DDS."""
import os
import signal
import socket
import subprocess
import threading
import time
from pathlib import Path

import rclpy
import yaml

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / 'src' / 'crossing_sim_bridge' / 'config' / 'scenario_short.yaml'
CACHE = os.environ.get('ABA_TEST_PASSAGE_CACHE', '/tmp/aba-crossing-test-passages')


def write_profile(tmp_path: Path, nodes: dict, executables: dict | None = None, **bringup) -> Path:
    cfg = {'nodes': list(nodes), 'executables': [(executables or {}).get(n, n) for n in nodes],
           'ready_timeout_s': 90.0, 'finish_grace_s': 1.0, **bringup}
    doc = {'aba_bringup': {'ros__parameters': cfg}}
    doc.update({name: {'ros__parameters': params} for name, params in nodes.items()})
    path = tmp_path / 'profile.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def processes_of(profile: Path) -> list[int]:
    """Pids of live (not zombie) processes started with this profile on their command line."""
    pids = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / 'cmdline').read_bytes().split(b'\0')
            state = (entry / 'stat').read_text().rsplit(')', 1)[1].split()[0]
        except OSError:
            continue
        if str(profile).encode() in cmdline and state != 'Z' and b'aba-bringup' not in b' '.join(cmdline[:2]):
            pids.append(int(entry.name))
    return pids


def alive(pid: int) -> bool:
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except OSError:
        return False
    return state != 'Z'


def wait_for(cond, timeout_s: float, period_s: float = 0.2) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(period_s)
    return cond()


class Output:
    """Reads a process's merged output in a thread; wait for a line."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.lines: list[str] = []
        self._thread = threading.Thread(target=self._read, args=(proc,), daemon=True)
        self._thread.start()

    def _read(self, proc: subprocess.Popen) -> None:
        for line in proc.stdout:
            self.lines.append(line)

    def wait(self, text: str, timeout_s: float) -> str:
        assert wait_for(lambda: any(text in line for line in self.lines), timeout_s), \
            f'{text!r} not seen; got {"".join(self.lines)[-3000:]}'
        return next(line for line in self.lines if text in line)

    @property
    def text(self) -> str:
        self._thread.join(5)
        return ''.join(self.lines)


def start(profile: Path, env: dict | None = None) -> tuple[subprocess.Popen, Output]:
    proc = subprocess.Popen(['aba-bringup', str(profile)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env)
    return proc, Output(proc)


def started_pids(line: str) -> dict[str, int]:
    """'aba-bringup: started a (pid 1), b (pid 2)' -> {a: 1, b: 2}"""
    out = {}
    for part in line.split('started ', 1)[1].split(', '):
        name, pid = part.strip().rstrip(')').split(' (pid ')
        out[name] = int(pid)
    return out


def test_sigkill_of_aba_bringup_leaves_no_node_behind(tmp_path, register):
    profile = write_profile(tmp_path, {
        'localizer_node': {'register_path': str(register)},
        'detector_node': {'db_path': str(tmp_path / 'h.sqlite')},
        'aba_record': {'output': str(tmp_path / 'bag')}}, executables={'aba_record': 'aba-record'})
    proc, out = start(profile)
    try:
        pids = started_pids(out.wait('started', 60))
        out.wait('all nodes up', 120)
        assert all(alive(p) for p in pids.values())
        proc.kill()
        proc.wait(10)
        assert wait_for(lambda: not any(alive(p) for p in pids.values()), 60), \
            {n: p for n, p in pids.items() if alive(p)}
        assert processes_of(profile) == []
        # the recorder got SIGTERM from the kernel, not SIGKILL: its bag was closed properly
        assert wait_for(lambda: (tmp_path / 'bag' / 'metadata.yaml').exists(), 10)
    finally:
        for p in processes_of(profile):
            os.kill(p, signal.SIGKILL)


def test_a_start_that_fails_stops_the_nodes_already_started(tmp_path, register):
    bad = tmp_path / 'bin' / 'broken_node'
    bad.parent.mkdir()
    bad.write_text('#!/nonexistent/interpreter\n')   # on PATH and executable, but exec fails
    bad.chmod(0o755)
    profile = write_profile(tmp_path, {'localizer_node': {'register_path': str(register)}, 'broken_node': {}})
    env = dict(os.environ, PATH=f'{bad.parent}:{os.environ["PATH"]}')
    proc = subprocess.run(['aba-bringup', str(profile)], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 1
    # aba-bringup's own lines (the localizer, stopped while Python was still starting, may print more)
    errors = [line for line in proc.stderr.splitlines() if line.startswith('aba-bringup: error')]
    assert len(errors) == 1 and 'broken_node' in errors[0] and 'cannot start' in errors[0], proc.stderr
    assert 'localizer_node=' in proc.stdout      # stopped, with its exit code
    assert processes_of(profile) == []


def test_a_node_failing_that_is_not_required_is_named_and_fails_the_run(tmp_path, register):
    """A non-required node that exits non-zero does not stop the others, but the run's exit code says it."""
    profile = write_profile(tmp_path, {
        'localizer_node': {'register_path': str(tmp_path / 'missing.csv')},
        'detector_node': {'db_path': ''}}, required=['detector_node'])
    proc, out = start(profile)
    try:
        out.wait('node localizer_node exited with code 2', 120)
        time.sleep(1.0)
        assert proc.poll() is None               # the detector goes on
        proc.send_signal(signal.SIGINT)
        proc.wait(60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, out.text
    assert 'detector_node=0' in out.text
    assert processes_of(profile) == []


def test_a_required_node_that_cannot_be_restarted_ends_the_run(tmp_path, register):
    profile = write_profile(tmp_path, {
        'detector_node': {'db_path': ''},
        'localizer_node': {'register_path': str(tmp_path / 'missing.csv')}},
        required=['localizer_node'], respawn=['localizer_node'], respawn_delay_s=0.2, respawn_max=1)
    proc = subprocess.run(['aba-bringup', str(profile)], capture_output=True, text=True, timeout=180)
    assert proc.returncode == 1
    assert 'respawned localizer_node' in proc.stdout                  # it was given its chance
    assert 'not respawned any more' in proc.stderr, proc.stderr
    assert 'required node localizer_node is down' in proc.stderr
    assert 'detector_node=0' in proc.stdout                           # the rest stopped cleanly
    assert processes_of(profile) == []


def test_readiness_and_watchdog_reach_the_notify_socket(tmp_path, register):
    """sd_notify(3) as systemd's Type=notify sees it: READY=1 after every node is up, then WATCHDOG=1."""
    sock_path = tmp_path / 'notify.sock'
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(str(sock_path))
    sock.settimeout(1.0)
    profile = write_profile(tmp_path, {'localizer_node': {'register_path': str(register)}})
    # 4 s: WATCHDOG=1 every 2 s; a gap must stay below the period even when CI stalls the process
    env = dict(os.environ, NOTIFY_SOCKET=str(sock_path), WATCHDOG_USEC='4000000')
    proc, out = start(profile, env)
    got: list[tuple[float, str]] = []
    try:
        deadline = time.monotonic() + 120
        def after_ready() -> list[str]:
            ms = [m for _, m in got]
            return next((ms[i + 1:] for i, m in enumerate(ms) if 'READY=1' in m), [])
        while time.monotonic() < deadline and sum('WATCHDOG=1' in m for m in after_ready()) < 3:
            try:
                got.append((time.monotonic(), sock.recv(4096).decode()))
            except TimeoutError:
                pass
        proc.send_signal(signal.SIGINT)
        proc.wait(60)
        while True:
            try:
                got.append((time.monotonic(), sock.recv(4096).decode()))
            except TimeoutError:
                break
    finally:
        sock.close()
        if proc.poll() is None:
            proc.kill()
    messages = [m for _, m in got]
    ready = [i for i, m in enumerate(messages) if 'READY=1' in m]
    assert len(ready) == 1, messages
    assert 'all nodes up' in out.text
    assert sum('WATCHDOG=1' in m for m in messages[ready[0]:]) >= 3, messages
    watchdog_t = [t for t, m in got if 'WATCHDOG=1' in m]
    gaps = [b - a for a, b in zip(watchdog_t, watchdog_t[1:])]
    assert max(gaps) < 4.0, gaps   # sent every WATCHDOG_USEC / 2: even with stalls no gap reaches the period
    assert 'STOPPING=1' in messages[-1]
    assert proc.returncode == 0


def test_sigkilled_node_of_a_running_chain_is_respawned_and_loses_no_passage_after_its_return(tmp_path):
    """The detector of a live simulated chain is SIGKILLed; it comes back (said on /diagnostics),
    the run goes on to its end, and every passage published after its return is assessed."""
    from aba_msgs.msg import CrossingAssessment, CrossingPassage
    from diagnostic_msgs.msg import DiagnosticArray

    from aba_acquisition.qos import EVENT_QOS
    register = tmp_path / 'register.csv'
    subprocess.run(['crossing-sim', 'route', str(SCENARIO), '--check', '--register', str(register)], check=True,
                   capture_output=True, timeout=300)
    profile = write_profile(tmp_path, {
        'sim_bridge_node': {'scenario': str(SCENARIO), 'rate': 0.5, 'wait_for_subscribers': 1, 'cache_dir': CACHE},
        'localizer_node': {'register_path': str(register), 'wait_for_subscribers': 2},   # detector, this test
        'detector_node': {'db_path': '', 'wait_for_subscribers': 1}},                      # this test
        finite_nodes=['sim_bridge_node'], respawn=['detector_node'], respawn_delay_s=0.5,
        stop_order=['sim_bridge_node', 'localizer_node', 'detector_node'], finish_grace_s=8.0)
    rclpy.init()
    node = rclpy.create_node('supervision_probe')
    passages: list[tuple[float, tuple]] = []
    assessments: set[tuple] = set()
    diags: list = []
    detector_alive: list[float] = []     # reception times of the detector's own /diagnostics

    def key(m) -> tuple:
        return m.header.stamp.sec, m.header.stamp.nanosec, m.channel_name

    node.create_subscription(CrossingPassage, 'crossings/passage',
                             lambda m: passages.append((time.monotonic(), key(m))), EVENT_QOS)
    node.create_subscription(CrossingAssessment, 'crossings/assessment', lambda m: assessments.add(key(m)), EVENT_QOS)

    def on_diagnostics(m) -> None:
        diags.extend(s for s in m.status if s.name == 'aba_bringup: detector_node')
        if any(s.name.startswith('detector_node: ') for s in m.status):
            detector_alive.append(time.monotonic())

    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 50)

    def spin_until(cond, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not cond():
            rclpy.spin_once(node, timeout_sec=0.1)
        return cond()

    proc, out = start(profile)
    try:
        pids = started_pids(out.wait('started', 60))
        assert spin_until(lambda: any('all nodes up' in line for line in out.lines), 180), out.text
        killed = time.monotonic()
        os.kill(pids['detector_node'], signal.SIGKILL)
        assert spin_until(lambda: any('respawned detector_node' in line for line in out.lines), 60), out.text
        respawned = time.monotonic()
        # back: the new process publishes (its subscriptions exist from its constructor on); the
        # graph alone would still show the killed one until its DDS lease expires
        assert spin_until(lambda: any(t > respawned for t in detector_alive), 60)
        back = time.monotonic()
        assert spin_until(lambda: proc.poll() is not None, 600), out.text
        spin_until(lambda: False, 2.0)          # the last assessments and statuses still on their way
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
        rclpy.shutdown()
    assert proc.returncode == 0, out.text
    assert 'node detector_node exited with code -9' in out.text
    after = [k for t, k in passages if t > back + 1.0]
    print(f'detector back on crossings/passage {back - killed:.1f} s after its SIGKILL; '
          f'{len(after)} of {len(passages)} passages after its return, all assessed')
    assert len(after) >= 4, (len(passages), out.text)
    assert [k for k in after if k not in assessments] == []
    restarted = [s for s in diags if {kv.key: kv.value for kv in s.values}.get('restarts') == '1']
    assert restarted and 'restarted 1 times' in restarted[-1].message
    assert processes_of(profile) == []
