"""`aba-service`: the generated systemd unit passes `systemd-analyze verify`; bad input is one line."""
import os
import pwd
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
PROFILE = ROOT / 'src' / 'aba_bringup' / 'config' / 'coach.yaml'


@pytest.fixture(scope='module')
def systemd_analyze() -> str:
    """Debian's systemd package provides systemd-analyze; installed here when missing (CI: root, Debian 12)."""
    if shutil.which('systemd-analyze') is None:
        env = dict(os.environ, DEBIAN_FRONTEND='noninteractive')
        subprocess.run(['apt-get', 'update', '-qq'], check=True, env=env, timeout=600)
        subprocess.run(['apt-get', 'install', '-y', '-qq', '--no-install-recommends', 'systemd'],
                       check=True, env=env, timeout=900)
    return shutil.which('systemd-analyze')


@pytest.fixture(scope='module')
def service_user() -> str:
    """An existing unprivileged account (Debian's base-passwd always has `daemon`)."""
    return next(u.pw_name for u in pwd.getpwall() if 0 < u.pw_uid < 65534 and u.pw_name != 'nobody')


def aba_service(*args, **kw):
    return subprocess.run(['aba-service', *map(str, args)], capture_output=True, text=True, timeout=60, **kw)


def test_installed_unit_is_clean_for_systemd_analyze_verify(tmp_path, systemd_analyze, service_user):
    proc = aba_service('install', PROFILE, '--user', service_user, '--unit-dir', tmp_path, '--workdir', tmp_path,
                       '--log-dir', tmp_path / 'logs')
    assert proc.returncode == 0, proc.stderr
    unit = tmp_path / 'aba-bringup.service'
    text = unit.read_text()
    for line in ('Type=notify', 'WatchdogSec=30', 'Restart=on-failure', f'User={service_user}',
                 'StandardOutput=journal', 'WantedBy=multi-user.target'):
        assert line in text.splitlines(), line
    exec_start = next(line for line in text.splitlines() if line.startswith('ExecStart='))
    assert 'tools/env.sh' in exec_start and f'exec aba-bringup {PROFILE}' in exec_start
    verify = subprocess.run([systemd_analyze, 'verify', str(unit)], capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0 and verify.stdout + verify.stderr == '', verify.stdout + verify.stderr
    # and uninstall removes it
    proc = aba_service('uninstall', '--unit-dir', tmp_path)
    assert proc.returncode == 0 and not unit.exists()


def test_the_unit_command_starts_aba_bringup_in_the_workspace_environment(tmp_path, service_user):
    """What ExecStart runs, run here with a clean environment: the profile's check is reached."""
    bad = tmp_path / 'bad.yaml'
    bad.write_text('aba_bringup:\n  ros__parameters:\n    nodes: [x]\n    executables: [no_such_executable_x]\n')
    text = aba_service('install', bad, '--user', service_user, '--unit-dir', tmp_path, '--dry-run').stdout
    assert not (tmp_path / 'aba-bringup.service').exists()       # dry run: nothing written
    line = next(x for x in text.splitlines() if x.startswith('ExecStart=')).split(' -c ', 1)[1]
    cmd = line[1:-1].replace('\\"', '"').replace('$$', '$').replace('%%', '%')
    proc = subprocess.run(['/bin/bash', '-c', cmd], capture_output=True, text=True, timeout=120,
                          env={'PATH': '/usr/bin:/bin', 'HOME': str(tmp_path)})
    assert proc.returncode == 2 and 'executable not found on PATH: no_such_executable_x' in proc.stderr, proc.stderr


def test_unwritable_unit_path_is_a_one_line_error(tmp_path, service_user):
    locked = tmp_path / 'ro'
    locked.mkdir()
    proc = aba_service('install', PROFILE, '--user', service_user, '--unit-dir', locked / 'missing' / 'dir')
    assert proc.returncode == 2
    assert proc.stderr.startswith('aba-service: error: cannot write') and proc.stderr.count('\n') == 1, proc.stderr


@pytest.mark.parametrize('args, message', [
    (['--user', 'root'], 'unprivileged user'),
    (['--user', 'no_such_user_x'], "no user 'no_such_user_x'"),
    (['--prefix', '/nonexistent'], 'no setup.bash'),
])
def test_bad_install_arguments_are_one_line_errors(tmp_path, service_user, args, message):
    proc = aba_service('install', PROFILE, '--unit-dir', tmp_path, '--user', service_user, *args)
    assert proc.returncode == 2 and message in proc.stderr and proc.stderr.count('\n') == 1, proc.stderr


def test_bad_profile_and_missing_unit_are_one_line_errors(tmp_path, service_user):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('aba_bringup:\n  ros__parameters:\n    nodes: [a]\n    respawn: [b]\n')
    proc = aba_service('install', bad, '--user', service_user, '--unit-dir', tmp_path)
    assert proc.returncode == 2 and 'respawn names nodes not in nodes: b' in proc.stderr
    proc = aba_service('uninstall', '--unit-dir', tmp_path)
    assert proc.returncode == 2 and 'not installed' in proc.stderr
