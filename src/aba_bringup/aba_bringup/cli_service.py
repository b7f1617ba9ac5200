"""`aba-service install PROFILE | uninstall`: run a bring-up profile as a systemd service on the coach PC.

    sudo aba-service install /etc/aba/coach.yaml --user aba        # starts at boot from now on
    aba-service install coach.yaml --user aba --dry-run             # print the unit, write nothing
    sudo aba-service uninstall

The unit (`Type=notify`) runs `aba-bringup PROFILE` in the workspace's environment (its
`tools/env.sh` when the workspace has one, else the install prefix's `setup.bash` on top of
`/opt/ros/jazzy`), as an unprivileged user, logging to the journal (`journalctl -u aba-bringup`).
systemd counts it started when aba-bringup reports READY=1 (every node up), restarts it on
failure, and kills and restarts it when its WATCHDOG=1 stops coming for `WatchdogSec`.
"""
from __future__ import annotations

import argparse
import os
import pwd
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from .profile import ProfileError, load_profile

UNIT_DIR = '/etc/systemd/system'
DEFAULT_NAME = 'aba-bringup'
WATCHDOG_S = 30          # aba-bringup sends WATCHDOG=1 every WatchdogSec/2
RESTART_S = 5


class ServiceError(RuntimeError):
    """One-line error of aba-service."""


def default_prefix() -> str:
    """The install prefix of the sourced workspace that holds aba_bringup ($COLCON_PREFIX_PATH)."""
    for prefix in os.environ.get('COLCON_PREFIX_PATH', '').split(os.pathsep):
        p = Path(prefix)
        if prefix and (p / 'setup.bash').is_file() and ((p / 'aba_bringup').is_dir()
                                                        or (p / 'share' / 'aba_bringup').is_dir()):
            return prefix
    raise ServiceError('cannot find the workspace install prefix (install/setup.bash) in $COLCON_PREFIX_PATH; '
                       'give --prefix')


def env_command(prefix: Path) -> str:
    """The shell line that sets up the workspace's environment."""
    env_sh = prefix.parent / 'tools' / 'env.sh'
    if env_sh.is_file():   # this repository's workspace: its venv or /opt/ros/jazzy, then the overlay
        return f'source {shlex.quote(str(env_sh))}'
    ros = '/opt/ros/jazzy/setup.bash'
    return f'{{ [ -f {ros} ] && source {ros}; }}; source {shlex.quote(str(prefix / "setup.bash"))}'


def systemd_quote(text: str) -> str:
    """`text` as one double-quoted systemd argument ($ and % escaped: no expansion)."""
    escaped = text.replace('\\', '\\\\').replace('"', '\\"').replace('$', '$$').replace('%', '%%')
    return f'"{escaped}"'


def render_unit(profile: str, user: str, prefix: str, workdir: str, log_dir: str = '',
                domain_id: int = 0, name: str = DEFAULT_NAME) -> str:
    """The systemd unit text for `aba-bringup PROFILE` run by `user` in `workdir`."""
    cmd = f'{env_command(Path(prefix))} && exec aba-bringup {shlex.quote(profile)}'
    if log_dir:
        cmd += f' --log-dir {shlex.quote(log_dir)}'
    return f"""\
# Written by aba-service install ({name}); remove with: aba-service uninstall --name {name}
[Unit]
Description=ABA crossing measurement suite: aba-bringup {Path(profile).name}
After=network-online.target time-sync.target
Wants=network-online.target

[Service]
Type=notify
NotifyAccess=main
User={user}
WorkingDirectory={workdir}
Environment=ROS_DOMAIN_ID={domain_id}
Environment=PYTHONUNBUFFERED=1
ExecStart=/bin/bash -c {systemd_quote(cmd)}
Restart=on-failure
RestartSec={RESTART_S}
TimeoutStartSec=180
TimeoutStopSec=90
WatchdogSec={WATCHDOG_S}
KillMode=mixed
StandardOutput=journal
StandardError=journal
SyslogIdentifier={name}

[Install]
WantedBy=multi-user.target
"""


def _systemctl(*args: str) -> None:
    if shutil.which('systemctl') is None or not Path('/run/systemd/system').is_dir():
        print(f'aba-service: systemd is not running here; run "systemctl {" ".join(args)}" on the coach PC')
        return
    proc = subprocess.run(['systemctl', *args], capture_output=True, text=True)
    if proc.returncode != 0:
        raise ServiceError(f'systemctl {" ".join(args)} failed: {" ".join(proc.stderr.split())}')


def install(args: argparse.Namespace) -> int:
    profile = os.path.abspath(args.profile)
    try:
        load_profile(profile, check_executables=False)   # the unit's environment has them, not ours
    except ProfileError as exc:
        raise ServiceError(str(exc)) from None
    try:
        account = pwd.getpwnam(args.user)
    except KeyError:
        raise ServiceError(f'no user {args.user!r} on this machine (create it: useradd --system {args.user})') from None
    if account.pw_uid == 0:
        raise ServiceError('the service must run as an unprivileged user, not root (give --user)')
    prefix = os.path.abspath(args.prefix or default_prefix())
    if not Path(prefix, 'setup.bash').is_file():
        raise ServiceError(f'{prefix}: no setup.bash (give the workspace install prefix with --prefix)')
    workdir = os.path.abspath(args.workdir or account.pw_dir)
    unit = render_unit(profile, args.user, prefix, workdir, log_dir=args.log_dir or '', domain_id=args.domain_id,
                       name=args.name)
    path = Path(args.unit_dir) / f'{args.name}.service'
    if args.dry_run:
        print(f'# {path}')
        print(unit, end='')
        return 0
    try:
        path.write_text(unit)
    except OSError as exc:
        raise ServiceError(f'cannot write {path}: {exc.strerror or exc}') from None
    print(f'aba-service: wrote {path}')
    if args.unit_dir == UNIT_DIR:
        _systemctl('daemon-reload')
        _systemctl('enable', f'{args.name}.service')
        print(f'aba-service: enabled; start now with "systemctl start {args.name}", '
              f'follow with "journalctl -u {args.name} -f"')
    return 0


def uninstall(args: argparse.Namespace) -> int:
    path = Path(args.unit_dir) / f'{args.name}.service'
    if not path.exists():
        raise ServiceError(f'{path}: not installed')
    if args.unit_dir == UNIT_DIR and not args.dry_run:
        _systemctl('disable', '--now', f'{args.name}.service')
    if args.dry_run:
        print(f'would remove {path}')
        return 0
    try:
        path.unlink()
    except OSError as exc:
        raise ServiceError(f'cannot remove {path}: {exc.strerror or exc}') from None
    if args.unit_dir == UNIT_DIR:
        _systemctl('daemon-reload')
    print(f'aba-service: removed {path}')
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='aba-service', description=__doc__.split('\n\n')[0])
    sub = ap.add_subparsers(dest='command', required=True)
    inst = sub.add_parser('install', help='write and enable the systemd unit of a profile')
    inst.add_argument('profile', help='bring-up profile (aba-bringup PROFILE)')
    inst.add_argument('--user', default=os.environ.get('SUDO_USER') or 'aba', help='account the service runs as')
    inst.add_argument('--prefix', help='workspace install prefix (default: the one aba-service runs from)')
    inst.add_argument('--workdir', help='working directory, where relative output paths go (default: the user\'s home)')
    inst.add_argument('--log-dir', help='also write each node\'s output to LOG_DIR/<node>.log')
    inst.add_argument('--domain-id', type=int, default=0, choices=range(0, 102), metavar='0..101',
                      help='ROS_DOMAIN_ID of the service (default 0)')
    uninst = sub.add_parser('uninstall', help='stop, disable and remove the unit')
    for p in (inst, uninst):
        p.add_argument('--name', default=DEFAULT_NAME, help='unit name (default aba-bringup)')
        p.add_argument('--unit-dir', default=UNIT_DIR, help=f'where the unit goes (default {UNIT_DIR})')
        p.add_argument('--dry-run', action='store_true', help='print what would be done, change nothing')
    args = ap.parse_args(argv)
    try:
        return install(args) if args.command == 'install' else uninstall(args)
    except ServiceError as exc:
        print(f'aba-service: error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
