"""Issue 18: the operator's page against the running simulated chain, in headless Chromium
(Debian's package, installed here if missing), and the run bundle the demo writes at the end.

Runs the main job itself (`tools/demo.py --scenario short` at 1x, so the live run lasts long
enough to be watched): while it runs, the page's DOM and a screenshot show the assessments the
chain produced; afterwards the bundle is under 5 % of the raw bag and reprocessing it with
`crossing-batch --recorded-passages` gives the assessments of the live run."""
from __future__ import annotations

import json
import shutil
import socket
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM_FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
                  '--disable-background-networking', '--disable-component-update', '--disable-sync']
LEVEL_RGB = {'OK': (0x2e, 0x7d, 0x32), 'ERROR': (0xc6, 0x28, 0x28)}   # the page's level badges
COMPARED = ('crossing_id', 'channel_name', 'stamp_ns', 'direction', 'wheel', 'assessed', 'level', 'message',
            'type1_detected', 'type2_detected')


def ensure_chromium() -> str:
    """Debian's chromium (`make test` installs it when missing: tools/test.sh)."""
    exe = shutil.which('chromium')
    assert exe, 'headless Chromium is needed (make test installs Debian\'s chromium)'
    return exe


def chromium(exe: str, *args: str) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run([exe, *CHROMIUM_FLAGS, f'--user-data-dir={profile}', *args],
                              capture_output=True, text=True, timeout=120)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def api(url: str) -> dict | None:
    try:
        with urllib.request.urlopen(url + 'api/status', timeout=5) as resp:
            return json.loads(resp.read())
    except OSError:
        return None


@pytest.fixture(scope='module')
def watched_demo(tmp_path_factory):
    """The demo on the short route at 1x; during the live run, the page as Chromium sees it."""
    exe = ensure_chromium()
    out = tmp_path_factory.mktemp('operator')
    port = free_port()
    proc = subprocess.Popen([sys.executable, str(ROOT / 'tools' / 'demo.py'), '--scenario', 'short', '--out',
                             str(out / 'demo'), '--rate', '1', '--status-port', str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stdout.readline, '')), daemon=True)
    reader.start()
    url = f'http://127.0.0.1:{port}/'
    seen = {}
    try:
        deadline = time.monotonic() + 900
        while time.monotonic() < deadline and proc.poll() is None:
            status = api(url)
            # S1 (OK) and S2 (ERROR) assessed, S3 not yet: a live chain with levels of two colours
            if status and len(status['last_assessments']) >= 4 and status['coach_level'] != 'STALE':
                seen['api'] = status
                # the page is static: what the DOM shows, its script fetched from /api/status and rendered
                seen['dom'] = chromium(exe, '--virtual-time-budget=3000', '--dump-dom', url).stdout
                seen['after'] = api(url)
                shot = out / 'status_page.png'
                chromium(exe, f'--screenshot={shot}', '--window-size=1400,900', '--virtual-time-budget=3000', url)
                seen['shot'] = shot
                break
            time.sleep(0.5)
        proc.wait(timeout=max(deadline - time.monotonic(), 1))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        reader.join(timeout=10)
    return out / 'demo', proc.returncode, ''.join(lines), seen, url


def test_demo_shows_the_page_address_and_succeeds(watched_demo):
    out, rc, log, _, url = watched_demo
    assert rc == 0, log[-4000:]
    assert f'status page: {url}' in log


def test_page_shows_the_chain_assessments_newest_first(watched_demo):
    out, _, log, seen, _ = watched_demo
    assert 'dom' in seen, 'the page never showed two assessments with a live coach status during the run'
    api_now = seen['api']
    assert set(api_now) >= {'run_id', 'coach_level', 'gps', 'sensors', 'recording', 'disk_free_gb',
                            'last_assessments'}
    assert api_now['run_id'] == 'live' and api_now['gps']['fixed'] and api_now['gps']['horizontal_sigma_m'] > 0
    assert api_now['recording']['path'].endswith('live_bag') and api_now['disk_free_gb'] > 0
    assert ({'localizer_node', 'detector_node', 'sim_bridge_node', 'aba_record'}
            <= {s['name'] for s in api_now['sensors']})
    dom = seen['dom']
    rows = dom.split('<tr class="assessment ')[1:]
    assert len(rows) >= len(api_now['last_assessments'])
    for a in api_now['last_assessments']:      # every assessment the page had is in the DOM, with its level
        assert any(a['crossing_id'] in r and a['message'] in r.replace('&amp;', '&') and r.startswith(a['level'])
                   for r in rows), a
    # what the chain produced: the same assessments are in the health database of the run
    con = sqlite3.connect(out / 'crossing_health.sqlite')
    messages = {r[0] for r in con.execute("SELECT message FROM assessments WHERE run_id = 'live'")}
    con.close()
    assert {a['message'] for a in api_now['last_assessments']} <= messages
    times = [a['time_utc'] for a in seen['after']['last_assessments']]
    assert times == sorted(times, reverse=True)       # newest first


def test_screenshot_shows_the_levels_in_colour(watched_demo):
    _, _, _, seen, _ = watched_demo
    pixels = np.asarray(Image.open(seen['shot']).convert('RGB')).astype(int)
    levels = {a['level'] for a in seen['api']['last_assessments']}
    assert levels >= {'OK', 'ERROR'}
    for level in LEVEL_RGB:
        near = (np.abs(pixels - LEVEL_RGB[level]).sum(axis=2) < 30).sum()
        assert near > 200, (level, near)


def test_bundle_small_and_reprocessing_gives_the_live_assessments(watched_demo, tmp_path):
    out, rc, log, _, _ = watched_demo
    assert rc == 0, log[-3000:]
    bundle = out / 'bundle'
    m = json.loads((bundle / 'manifest.json').read_text())
    assert m['run_id'] == 'live' and m['coach'] and m['parameters']['sha256'] and m['calibration']['sha256']
    assert m['bundle_size_bytes'] < 0.05 * m['raw_bag']['size_bytes'], (m['bundle_size_bytes'], m['raw_bag'])
    again = tmp_path / 'again.json'
    proc = subprocess.run(m['reprocess'].split() + ['--json', str(again), '--quiet'], cwd=bundle,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    con = sqlite3.connect(out / 'crossing_health.sqlite')
    con.row_factory = sqlite3.Row
    live = sorted(tuple(r[k] for k in COMPARED) for r in con.execute(
        "SELECT * FROM assessments WHERE run_id = 'live'"))
    con.close()
    replay = sorted(tuple(r[k] if not isinstance(r[k], bool) else int(r[k]) for k in COMPARED)
                    for r in json.loads(again.read_text()))
    assert len(live) == m['health_rows'] > 0
    assert replay == live
