"""`make demo`: the main job, end to end on the simulated coach (no hardware).

1. calibration: nominal crossings (both directions, both speeds) synthesized to a bag, localized
   and assessed by the batch path, gamma fitted per type/direction/wheel with its speed model;
2. the previous inspection run (crossing D6 degraded, thesis 5.4) through the batch path into
   the health database;
3. today's run LIVE: `aba-bringup` starts the bridge, localizer, detector and recorder as
   separate processes over DDS; every assessment is printed as it arrives;
4. the recorded bag replayed offline through the batch path: same assessments as live;
5. the per-crossing health table, the HTML report, and where the bag and the report are;
   the run bundle for the office (`aba-export`: passages, assessments, rows, report, manifest).

While the live run goes on, `aba-status` serves the operator's page (its address is printed)
and `aba-aggregator` rolls every node's status up into the coach status it shows.

`--scenario short` runs the same on the short test route (used by the system test).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SIM_CONFIG = ROOT / 'src' / 'crossing_sim_bridge' / 'config'
PROFILE = ROOT / 'src' / 'aba_bringup' / 'config' / 'simulated.yaml'
ROUTES = {   # name: (calibration scenario, previous run or None, live run)
    'demo': ('scenario_calibration.yaml', 'scenario_demo.yaml', 'scenario_demo_repaired.yaml'),
    'short': ('scenario_short_calibration.yaml', None, 'scenario_short.yaml'),
}
COMPARED = ('crossing_id', 'channel_name', 'direction', 'wheel', 'assessed', 'level', 'type1_detected',
            'type2_detected')
#: live and replay see the topics interleaved differently (arrival at the localizer vs the
#: recorder's log time), but the localizer merges them in stamp order: the same numbers, up to
#: the health database's float storage
REL_TOL = 1e-9
NUMBERS = ('speed_mps', 'gamma', 'sawp_band1_at_impact', 'sawp_band2_at_impact')
T0 = time.monotonic()


def say(text: str) -> None:
    print(f'[demo {time.monotonic() - T0:6.1f} s] {text}', flush=True)


def tool(*cmd: str, quiet: bool = True) -> str:
    """Run one of the suite's tools; its output is shown only when it fails (or not quiet)."""
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if proc.returncode != 0:
        sys.stderr.write(proc.stdout + proc.stderr)
        raise SystemExit(f'demo: {cmd[0]} failed with exit code {proc.returncode}')
    if not quiet:
        print(proc.stdout, end='')
    return proc.stdout


def scenario_path(name: str) -> Path:
    for folder in (SIM_CONFIG, ROOT / 'tests' / 'data'):
        if (folder / name).exists():
            return folder / name
    raise SystemExit(f'demo: scenario {name} not found')


def calibrate(out: Path, scenario: str) -> Path:
    say(f'1/5 calibration from nominal crossings ({scenario})')
    tool('crossing-sim', 'route', scenario_path(scenario), '--bag', out / 'calibration_raw',
         '--register', out / 'calibration_register.csv')
    tool('crossing-batch', out / 'calibration_raw', '--register', out / 'calibration_register.csv',
         '--run-id', 'calibration', '--out-bag', out / 'calibration_passages', '--quiet')
    cal = out / 'calibration.yaml'
    print(tool('crossing-calibrate', '--bag', out / 'calibration_passages', '--out', cal), end='')
    return cal


def previous_run(out: Path, scenario: str, calibration: Path, db: Path) -> Path:
    say(f'2/5 previous inspection run through the batch path ({scenario})')
    tool('crossing-sim', 'route', scenario_path(scenario), '--bag', out / 'previous_raw',
         '--register', out / 'register.csv', '--truth', out / 'previous_truth.json')
    tool('crossing-batch', out / 'previous_raw', '--register', out / 'register.csv', '--calibration', calibration,
         '--db', db, '--run-id', 'previous', '--out-bag', out / 'previous_assessed', '--quiet')
    return out / 'previous_assessed'


def status_port_free(preferred: int) -> int:
    """`preferred` if nothing listens there, else a free port (another demo may hold 8080)."""
    with socket.socket() as s:
        try:
            s.bind(('127.0.0.1', preferred))
            return preferred
        except OSError:
            s.bind(('127.0.0.1', 0))
            say(f'   port {preferred} is in use: the status page takes {s.getsockname()[1]}')
            return s.getsockname()[1]


def add_operator_nodes(doc: dict, status_port: int) -> None:
    """The coach status aggregator and the operator's page, started with the chain."""
    cfg = doc['aba_bringup']['ros__parameters']
    chain = list(cfg['nodes'])
    for name, exe in (('aba_aggregator', 'aba-aggregator'), ('aba_status', 'aba-status')):
        if name not in cfg['nodes']:
            cfg['nodes'].append(name)
            cfg['executables'].append(exe)
            if 'stop_order' in cfg:
                cfg['stop_order'].append(name)   # after the chain: the page shows the last assessments
    doc.setdefault('aba_aggregator', {'ros__parameters': {}})['ros__parameters'].setdefault('expected_nodes', chain)
    doc.setdefault('aba_status', {'ros__parameters': {}})['ros__parameters']['port'] = status_port


def live_profile(out: Path, scenario: str, calibration: Path, db: Path, rate: float, status_port: int) -> Path:
    """A copy of the 'simulated' bring-up profile with this run's paths."""
    doc = yaml.safe_load(PROFILE.read_text())
    doc['sim_bridge_node']['ros__parameters'].update(
        scenario=str(scenario_path(scenario)), rate=float(rate), truth_path=str(out / 'live_truth.json'))
    doc['localizer_node']['ros__parameters'].update(register_path=str(out / 'register.csv'), run_id='live')
    doc['detector_node']['ros__parameters'].update(calibration_file=str(calibration), db_path=str(db),
                                                   wait_for_subscribers=3)   # recorder, this monitor, page
    doc['aba_record']['ros__parameters'].update(output=str(out / 'live_bag'), run_id='live')
    add_operator_nodes(doc, status_port)
    path = out / 'simulated.yaml'
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def live_run(out: Path, profile: Path) -> list:
    """Bring up the chain, print each assessment as it arrives, return them."""
    import rclpy
    from aba_msgs.msg import CrossingAssessment, CrossingHealth

    from aba_acquisition import topics
    from aba_acquisition.qos import qos_of
    from crossing_detector.evaluation import LEVEL_NAMES
    from crossing_detector.passage import DIRECTIONS, WHEELS

    say('3/5 live run: aba-bringup (bridge -> localizer -> detector, recorder) over DDS')
    rclpy.init()
    node = rclpy.create_node('aba_demo_monitor')
    got: list = []

    def on_assessment(m) -> None:
        got.append(m)
        expected = ''
        truth = out / 'live_truth.json'
        if truth.exists():
            expected = f'/{len(json.loads(truth.read_text())["impacts"])}'
        say(f'   {len(got)}{expected} {m.crossing_id} {DIRECTIONS[m.direction]:8s} {WHEELS[m.wheel]:7s} '
            f'{m.speed_mps * 3.6:4.1f} km/h  {LEVEL_NAMES[m.level]:5s} {m.message}')

    def on_health(m) -> None:
        say(f'   crossing {m.crossing_id}: {m.verdict} (confidence {m.confidence:.3f}, '
            f'{m.passages}/{m.wheels} wheels)')

    node.create_subscription(CrossingAssessment, topics.ASSESSMENT.name, on_assessment, qos_of(topics.ASSESSMENT))
    node.create_subscription(CrossingHealth, topics.CROSSING_HEALTH.name, on_health, qos_of(topics.CROSSING_HEALTH))
    bringup = subprocess.Popen(['aba-bringup', str(profile), '--log-dir', str(out / 'logs')])
    port = yaml.safe_load(profile.read_text())['aba_status']['ros__parameters']['port']
    say(f'   status page: http://127.0.0.1:{port}/ (live while the run goes on; JSON at /api/status)')
    try:
        while bringup.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        bringup.send_signal(2)
        bringup.wait()
        raise
    finally:
        node.destroy_node()
        rclpy.shutdown()
    if bringup.returncode != 0:
        raise SystemExit(f'demo: aba-bringup failed (exit {bringup.returncode}); logs in {out / "logs"}')
    return got


def live_records(db: Path) -> list:
    from crossing_detector.health_db import HealthDB
    with HealthDB(db) as h:
        return [r for cid in h.crossing_ids() for r in h.history(cid) if r.run_id == 'live']


def same(a: dict, b: dict) -> bool:
    if any(a[k] != b[k] for k in COMPARED):
        return False
    for k in NUMBERS:
        if (a[k] is None) != (b[k] is None) or (a[k] is not None and not math.isclose(a[k], b[k], rel_tol=REL_TOL)):
            return False
    return True


def check_live_inputs(bag_dir: Path) -> bool:
    """The live localizer's last input counts (its /diagnostics, recorded) against the bag's
    message counts: a stream message the live localizer never got makes the replay differ."""
    from aba_acquisition import topics
    from aba_acquisition.bag import bag_info, decode, read_messages
    from crossing_detector.localizer_input import INPUT_TOPICS
    counts = {t: i.count for t, i in bag_info(bag_dir).topics.items()}
    last = {}
    for m in read_messages(bag_dir, topics=[topics.DIAGNOSTICS.bag_name]):
        for st in decode(m.msgtype, m.cdr).status:
            if st.name.endswith('localizer_node: passages'):
                last = {kv.key: kv.value for kv in st.values}
    ok = True
    for kind, input_topic in INPUT_TOPICS.items():
        topic = input_topic.bag_name
        got, recorded = int(last.get(f'inputs_{kind}', -1)), counts.get(topic, 0)
        if got != recorded:
            ok = False
            say(f'   the live localizer received {got} of the {recorded} {topic} messages in the bag')
    return ok


def replay(out: Path, profile: Path, live: list) -> tuple[int, int]:
    say('4/5 offline replay of the recorded bag through the batch path')
    replay_json = out / 'replay.json'
    tool('crossing-batch', out / 'live_bag', '--params', profile, '--run-id', 'live', '--json', replay_json,
         '--crossings-json', out / 'replay_crossings.json', '--quiet')
    offline = json.loads(replay_json.read_text())
    key = lambda r: (r['crossing_id'], r['channel_name'], r['stamp_ns'])   # noqa: E731
    live_by = {key(r): r for r in live}
    matched = 0
    for r in offline:
        other = live_by.get(key(r))
        if other is not None and same(other, r):
            matched += 1
            continue
        diff = 'no live assessment' if other is None else ', '.join(
            f'{k} {other[k]} live vs {r[k]} replay' for k in COMPARED + NUMBERS if other[k] != r[k])
        say(f'   replay differs: {r["crossing_id"]} {r["channel_name"]} at {r["stamp_ns"]}: {diff}')
    missing = set(live_by) - {key(r) for r in offline}
    for k in sorted(missing):
        say(f'   replay differs: {k[0]} {k[1]} at {k[2]}: not found by the offline replay')
    return matched, max(len(offline), len(live))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--scenario', choices=sorted(ROUTES), default='demo')
    ap.add_argument('--out', default=str(ROOT / 'out' / 'demo'))
    ap.add_argument('--rate', type=float, default=float(os.environ.get('DEMO_RATE', '1.0')),
                    help='live run pace, x real time (default 1; env DEMO_RATE)')
    ap.add_argument('--status-port', type=int, default=int(os.environ.get('DEMO_STATUS_PORT', '8080')),
                    help='port of the operator\'s status page (default 8080; env DEMO_STATUS_PORT)')
    args = ap.parse_args(argv)
    out = Path(args.out).resolve()
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    db = out / 'crossing_health.sqlite'
    cal_scn, previous_scn, live_scn = ROUTES[args.scenario]

    calibration = calibrate(out, cal_scn)
    bags = [out / 'live_bag']
    if previous_scn:
        bags.append(previous_run(out, previous_scn, calibration, db))
    else:   # the register of the live route
        tool('crossing-sim', 'route', scenario_path(live_scn), '--check', '--register', out / 'register.csv')
    profile = live_profile(out, live_scn, calibration, db, args.rate, status_port_free(args.status_port))
    messages = live_run(out, profile)
    from dataclasses import asdict

    from crossing_detector.health_table import format_table
    records = live_records(db)
    live = [asdict(r) for r in records]
    inputs_ok = check_live_inputs(out / 'live_bag')
    matched, total = replay(out, profile, live)
    say(f'   offline replay: {matched}/{total} assessments identical to the live run')
    say('5/5 health table of the live run, report')
    print(format_table(records))
    report = out / 'report.html'
    tool('crossing-report', '--db', db, *[a for b in bags for a in ('--bag', b)], '--out', report)
    bundle = out / 'bundle'
    say('   run bundle for the office: ' + tool('aba-export', out / 'live_bag', '--out', bundle).strip())
    manifest = json.loads((bundle / 'manifest.json').read_text())
    summary = {'assessments_live': len(messages), 'db_rows_live': len(records), 'replay_matched': matched,
               'replay_total': total, 'live_inputs_complete': inputs_ok, 'bag': str(out / 'live_bag'),
               'report': str(report), 'db': str(db),
               'truth': str(out / 'live_truth.json'), 'bundle': str(bundle),
               'bundle_bytes': manifest['bundle_size_bytes'], 'raw_bag_bytes': manifest['raw_bag']['size_bytes'],
               'wall_time_s': round(time.monotonic() - T0, 1)}
    (out / 'summary.json').write_text(json.dumps(summary, indent=1))
    say(f'bag:    {out / "live_bag"}')
    say(f'report: {report}')
    say(f'health database: {db}')
    say(f'bundle: {bundle}')
    ok = len(messages) == len(records) > 0 and matched == total and inputs_ok
    say('done' if ok else 'done, with differences (see above)')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
