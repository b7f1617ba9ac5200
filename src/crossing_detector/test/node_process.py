"""Stopping a node started as a subprocess by a test (shared by the node tests of this package)."""
import signal
import subprocess


def stop_node(proc: subprocess.Popen) -> str:
    """SIGINT the node (SIGKILL after 10 s) and return what it printed."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.stdout.read()
