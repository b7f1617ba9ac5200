"""sd_notify(3) datagrams on a real AF_UNIX socket, as systemd receives them."""
import os
import socket

from aba_bringup.sd_notify import Notifier


def receiver(address):
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(address)
    sock.settimeout(5.0)
    return sock


def test_ready_watchdog_stopping_on_a_path_socket(tmp_path):
    path = str(tmp_path / 'notify')
    with receiver(path) as sock:
        n = Notifier({'NOTIFY_SOCKET': path, 'WATCHDOG_USEC': '30000000'})
        assert n.enabled and n.watchdog_interval_s == 15.0
        assert n.ready('3 nodes up') and n.watchdog() and n.stopping()
        assert [sock.recv(256) for _ in range(3)] == [b'READY=1\nSTATUS=3 nodes up', b'WATCHDOG=1', b'STOPPING=1']


def test_abstract_socket_address(tmp_path):
    name = f'aba-notify-test-{os.getpid()}'
    with receiver('\0' + name) as sock:
        assert Notifier({'NOTIFY_SOCKET': '@' + name}).ready()
        assert sock.recv(256) == b'READY=1'


def test_without_systemd_nothing_is_sent_and_a_dead_socket_is_not_fatal(tmp_path):
    assert not Notifier({}).enabled and Notifier({}).ready() is False
    assert Notifier({'NOTIFY_SOCKET': str(tmp_path / 'gone')}).watchdog() is False
    # a watchdog meant for another process (WATCHDOG_PID) is not ours to serve
    assert Notifier({'NOTIFY_SOCKET': 'x', 'WATCHDOG_USEC': '1000', 'WATCHDOG_PID': '1'}).watchdog_interval_s is None
