"""systemd's readiness protocol, sd_notify(3), on a plain AF_UNIX datagram socket (no libsystemd).

With ``Type=notify`` systemd sets ``$NOTIFY_SOCKET`` for the service; ``READY=1`` tells it the
service is up, ``WATCHDOG=1`` must then arrive at least every ``$WATCHDOG_USEC`` µs
(``WatchdogSec=``), ``STOPPING=1`` and ``STATUS=...`` are informational. Without
``$NOTIFY_SOCKET`` (started by hand) every call is a no-op.
"""
from __future__ import annotations

import os
import socket


class Notifier:
    """Sends sd_notify messages to ``$NOTIFY_SOCKET`` (path or abstract ``@name``), if set."""

    def __init__(self, environ: dict[str, str] | None = None) -> None:
        env = os.environ if environ is None else environ
        path = env.get('NOTIFY_SOCKET', '')
        self.address = '\0' + path[1:] if path.startswith('@') else path
        usec = env.get('WATCHDOG_USEC', '')
        pid = env.get('WATCHDOG_PID', '')
        watchdog_for_us = usec.isdigit() and (not pid or pid == str(os.getpid()))
        #: the interval at which to send WATCHDOG=1: half the watchdog period [s] (sd_watchdog_enabled(3))
        self.watchdog_interval_s = int(usec) / 2e6 if watchdog_for_us and int(usec) > 0 else None

    @property
    def enabled(self) -> bool:
        return bool(self.address)

    def notify(self, *fields: str) -> bool:
        """Send ``KEY=VALUE`` fields in one datagram; False when not under systemd or it failed."""
        if not self.address:
            return False
        try:
            with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM) as sock:
                sock.connect(self.address)
                sock.sendall('\n'.join(fields).encode())
            return True
        except OSError:
            return False

    def ready(self, status: str = '') -> bool:
        return self.notify('READY=1', *([f'STATUS={status}'] if status else []))

    def watchdog(self) -> bool:
        return self.notify('WATCHDOG=1')

    def stopping(self) -> bool:
        return self.notify('STOPPING=1')

    def status(self, text: str) -> bool:
        return self.notify(f'STATUS={text}')
