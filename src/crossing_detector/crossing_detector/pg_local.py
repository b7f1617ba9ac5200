"""A throwaway PostgreSQL server on loopback, for the tests and benchmarks of the health store.

    with LocalPostgres() as pg:          # initdb into a temp dir, postgres on 127.0.0.1:<free port>
        HealthDB(pg.url('health'))       # postgresql://fleet@127.0.0.1:PORT/health

Debian's ``postgresql`` package provides the server (`ensure_server` installs it with apt-get
when it is missing and we are root, as on a fresh CI machine). postgres refuses to run as root:
as root the server runs as the package's unprivileged ``postgres`` user (`runuser`). Trust
authentication, loopback only, the socket in the data directory; everything is removed on exit.
"""
from __future__ import annotations

import glob
import os
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path

SERVER_PACKAGE = 'postgresql'
SUPERUSER = 'fleet'
_BINDIR_GLOB = '/usr/lib/postgresql/*/bin'


def server_bindir() -> Path | None:
    """The directory of initdb/pg_ctl/postgres (newest Debian major version first), or None."""
    for d in sorted(glob.glob(_BINDIR_GLOB), key=lambda p: int(Path(p).parent.name), reverse=True):
        if Path(d, 'initdb').exists():
            return Path(d)
    found = shutil.which('initdb')
    return Path(found).parent if found else None


def ensure_server() -> Path:
    """The server's bin directory, installing Debian's `postgresql` first if needed (idempotent)."""
    bindir = server_bindir()
    if bindir is not None:
        return bindir
    if os.geteuid() != 0 or shutil.which('apt-get') is None:
        raise RuntimeError('PostgreSQL server not installed: apt-get install postgresql (needs root)')
    env = {**os.environ, 'DEBIAN_FRONTEND': 'noninteractive'}
    subprocess.run(['apt-get', 'update', '-qq'], check=True, env=env, stdout=subprocess.DEVNULL)
    subprocess.run(['apt-get', 'install', '-y', '-qq', '--no-install-recommends', SERVER_PACKAGE],
                   check=True, env=env, stdout=subprocess.DEVNULL)
    bindir = server_bindir()
    if bindir is None:
        raise RuntimeError('apt-get installed postgresql but initdb is not found')
    return bindir


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class LocalPostgres:
    """initdb + pg_ctl start on 127.0.0.1:`port`; `stop()` (or leaving the `with`) removes it all."""

    def __init__(self, port: int | None = None, start_timeout_s: float = 120.0) -> None:
        self.bindir = ensure_server()
        self.port = port or free_port()
        self.root = Path(tempfile.mkdtemp(prefix='aba-pg-'))
        self.data = self.root / 'data'
        self.log = self.root / 'server.log'
        self._as_postgres = os.geteuid() == 0
        if self._as_postgres:
            shutil.chown(self.root, 'postgres', 'postgres')
        try:
            self._run('initdb', '-D', str(self.data), '-U', SUPERUSER, '--auth=trust', '-E', 'UTF8',
                      '--no-sync', timeout=start_timeout_s)
            opts = (f"-c listen_addresses=127.0.0.1 -p {self.port} -c unix_socket_directories='{self.data}' "
                    '-c fsync=on -c max_connections=100')
            self._run('pg_ctl', '-D', str(self.data), '-l', str(self.log), '-o', opts, '-w',
                      '-t', str(int(start_timeout_s)), 'start', timeout=start_timeout_s + 10)
            self._wait_ready(start_timeout_s)
        except BaseException:
            self.stop()
            raise

    def _run(self, tool: str, *args: str, timeout: float) -> None:
        cmd = [str(self.bindir / tool), *args]
        if self._as_postgres:
            cmd = ['runuser', '-u', 'postgres', '--', *cmd]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        if proc.returncode != 0:
            log = self.log.read_text()[-2000:] if self.log.exists() else ''
            raise RuntimeError(f'{tool} failed ({proc.returncode}): {proc.stderr.strip()} {log}')

    def _wait_ready(self, timeout_s: float) -> None:
        import psycopg
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                psycopg.connect(self.url('postgres'), connect_timeout=5).close()
                return
            except psycopg.OperationalError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)

    def url(self, database: str = 'postgres') -> str:
        return f'postgresql://{SUPERUSER}@127.0.0.1:{self.port}/{database}'

    def create_database(self, name: str) -> str:
        """A new empty database; returns its URL."""
        import psycopg
        with psycopg.connect(self.url('postgres'), autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def stop(self) -> None:
        if (self.data / 'postmaster.pid').exists():
            try:
                self._run('pg_ctl', '-D', str(self.data), '-m', 'fast', '-w', 'stop', timeout=60)
            except (RuntimeError, subprocess.TimeoutExpired):
                self._run('pg_ctl', '-D', str(self.data), '-m', 'immediate', 'stop', timeout=60)
        shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> LocalPostgres:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
