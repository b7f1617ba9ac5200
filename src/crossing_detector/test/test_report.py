"""`crossing-report`: a health database of three runs (thesis 5.4: nominal, degraded, repaired)
plus real MCAP bags of the passages -> one self-contained HTML file whose tables say the right
thing and whose figures decode."""
import base64
import io
import shutil
import subprocess
from html.parser import HTMLParser

import numpy as np
import pytest
from PIL import Image

from aba_acquisition.bag import BagWriter
from crossing_detector.assess import DEFAULT_CONFIG
from crossing_detector.evaluation import evaluate
from crossing_detector.health_db import HealthDB, health_record
from crossing_detector.passage_conv import passage_to_msg
from crossing_detector.report import change

from synthetic_passages import nominal_calibration, synthetic_passage

DAY_NS = 86_400 * 10**9
PLAN = {   # run -> crossing -> (kind, passage overrides)
    'run-2025-01': {'A': ('nominal', {}), 'B': ('nominal', {}), 'C': ('type2', {'crossing_type': '60E1-1:12'})},
    'run-2025-06': {'A': ('degraded', {'impact_where_expected': False}), 'B': ('nominal', {}),
                    'C': ('type2', {'crossing_type': '60E1-1:12'})},
    'run-2025-09': {'A': ('repaired', {}), 'B': ('type2', {}), 'C': ('type2', {'crossing_type': '60E1-1:12'}),
                    'D': ('nominal', {'complete': False, 'flags': ['missing_samples']})},
}


@pytest.fixture(scope='module')
def data(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('report')
    cal = nominal_calibration()
    bags = []
    with HealthDB(tmp / 'health.sqlite') as db:
        for k, (run, crossings) in enumerate(PLAN.items()):
            bags.append(tmp / f'{run}.mcap')
            with BagWriter(bags[-1]) as w:
                for j, (cid, (kind, extra)) in enumerate(crossings.items()):
                    p = synthetic_passage(kind, crossing_id=cid, run_id=run, speed_mps=28.0 + k, seed=10 * k + j,
                                          stamp_ns=1_735_700_000_000_000_000 + k * 120 * DAY_NS + j * 10**9, **extra)
                    db.append(health_record(p, evaluate(p, cal, DEFAULT_CONFIG), DEFAULT_CONFIG, 'test-1'))
                    w.write('crossings/passage', 'aba_msgs/msg/CrossingPassage', passage_to_msg(p), p.stamp_ns)
    return tmp, bags


class Page(HTMLParser):
    """Tables as lists of rows of cell texts, images, links, external references."""

    def __init__(self, text):
        super().__init__()
        self.tables, self.images, self.ids, self.external = [], [], set(), []
        self._cell = None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if 'id' in a:
            self.ids.add(a['id'])
        for key in ('src', 'href'):
            if key in a and not a[key].startswith(('data:', '#')):
                self.external.append(a[key])
        if tag == 'table':
            self.tables.append([])
        elif tag == 'tr':
            self.tables[-1].append([])
        elif tag in ('td', 'th'):
            self._cell = []
        elif tag == 'img':
            self.images.append(a)

    def handle_endtag(self, tag):
        if tag in ('td', 'th'):
            self.tables[-1][-1].append(' '.join(''.join(self._cell).split()))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def report(tmp, *args):
    out = tmp / 'report.html'
    r = subprocess.run(['crossing-report', '--db', tmp / 'health.sqlite', *args, '--out', out],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r, Page(out.read_text(encoding='utf-8'))


@pytest.fixture(scope='module')
def page(data):
    tmp, bags = data
    return report(tmp, '--bag', *bags)


def test_summary_table_worst_first_with_latest_verdicts(page):
    r, pg = page
    assert '4 crossings (1 ERROR, 1 STALE, 2 WARN), 3 window figures' in r.stdout
    head, *rows = pg.tables[0]
    col = {name: i for i, name in enumerate(head)}
    by_id = {row[0]: row for row in rows}
    assert [row[0] for row in rows] == ['A', 'B', 'D', 'C']    # ERROR, WARN (by id), then STALE
    a = by_id['A']
    assert a[col['level']] == 'ERROR' and a[col['type 1 (severity)']].startswith('yes')
    assert a[col['type 2 (severity) location']].startswith('yes') and ' m' in a[col['type 2 (severity) location']]
    assert a[col['change since previous run']].startswith('improved (severity -')
    assert by_id['B'][col['change since previous run']] == 'degraded: type 2 appeared'
    assert by_id['C'][col['level']] == 'STALE' and by_id['C'][col['calibration']] == 'missing'
    assert by_id['D'][col['message']] == 'incomplete: missing_samples'
    assert by_id['D'][col['type 1 (severity)']] == '–'


def test_history_tables_tell_degraded_then_repaired(page):
    _, pg = page
    histories = pg.tables[1:]
    a = histories[0]                     # detail sections follow the summary order: A first
    col = {name: i for i, name in enumerate(a[0])}
    changes = [row[col['change']] for row in a[1:]]
    assert changes[0] == 'first assessment' and changes[1] == 'degraded: type 1, type 2 appeared'
    assert changes[2].startswith('improved')
    # relative change of band 2 at the impact after the repair is negative (thesis 5.4.2: -31 %)
    assert '(-' in a[3][col['SAWP b2 at impact']] and '(+' in a[2][col['SAWP b2 at impact']]
    assert [row[col['run']] for row in a[1:]] == list(PLAN)
    integrity = [row[col['position sigma m, impact where expected']] for row in a[1:]]
    assert integrity == ['0.20, yes', '0.20, no', '0.20, yes']


def test_images_embedded_and_decode(page, data):
    _, pg = page
    assert pg.external == []             # self-contained: nothing loaded from elsewhere
    assert {'c-A', 'c-B', 'c-C', 'c-D'} <= pg.ids
    alts = [img['alt'] for img in pg.images]
    # window figures for A, B, C (not calibrated: raw); D is incomplete; histories for A and B
    assert sorted(alts) == sorted(['ABA, WPS and SAWP of A', 'history of A', 'ABA, WPS and SAWP of B',
                                   'history of B', 'ABA, WPS and SAWP of C'])
    for img in pg.images:
        assert img['src'].startswith('data:image/png;base64,')
        png = Image.open(io.BytesIO(base64.b64decode(img['src'].split(',', 1)[1])))
        png.load()
        assert png.format == 'PNG' and png.width > 600 and png.height > 250
        assert png.mode == 'P' and len(png.getcolors(256)) > 16    # 256-colour palette, not a flat one
        pixels = np.asarray(png.convert('L'))
        assert pixels.std() > 10           # a picture, not a blank canvas


def test_without_bags_histories_only(data):
    tmp, _ = data
    r, pg = report(tmp)
    assert '0 window figures' in r.stdout and 'no window in the bags for: A, B, D, C' in r.stderr
    assert sorted(img['alt'] for img in pg.images) == ['history of A', 'history of B']


def test_missing_db_is_an_error(tmp_path):
    r = subprocess.run(['crossing-report', '--db', tmp_path / 'none.sqlite', '--out', tmp_path / 'r.html'],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and 'does not exist' in r.stderr and not (tmp_path / 'r.html').exists()


def _rec(t1=False, t2=False, sev=0.0, assessed=True):
    from test_health_db import record
    return record(assessed=assessed, type1_detected=t1 if assessed else None, type2_detected=t2 if assessed else None,
                  type1_severity=sev if t1 else 0.0, type2_severity=sev if t2 else 0.0)


def test_change_classification():
    assert change(None, _rec()) == 'first assessment'
    assert change(_rec(), _rec(t1=True, sev=1.5)) == 'degraded: type 1 appeared'
    assert change(_rec(t1=True, t2=True, sev=2.0), _rec()) == 'repaired / renewed: nominal again'
    assert change(_rec(t1=True, t2=True, sev=2.0), _rec(t1=True, sev=2.0)) == 'partly repaired: type 2 gone'
    assert change(_rec(t2=True, sev=2.0), _rec(t2=True, sev=1.7)) == 'improved (severity -15%)'
    assert change(_rec(t2=True, sev=2.0), _rec(t2=True, sev=2.5)) == 'worse (severity +25%)'
    assert change(_rec(t2=True, sev=2.0), _rec(t2=True, sev=2.1)) == 'unchanged (still degraded)'
    assert change(_rec(), _rec(assessed=False)) == 'not assessed'


def test_renders_in_headless_chromium(page, data, tmp_path):
    assert shutil.which('chromium'), 'headless Chromium is needed (make test installs Debian\'s chromium)'
    tmp, _ = data
    shot = tmp_path / 'shot.png'
    subprocess.run(['chromium', '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
                    '--disable-background-networking', '--disable-component-update', '--disable-sync',
                    f'--user-data-dir={tmp_path / "profile"}', f'--screenshot={shot}', '--window-size=1400,2000',
                    (tmp / 'report.html').as_uri()], capture_output=True, timeout=120)
    pixels = np.asarray(Image.open(shot).convert('RGB'))
    assert pixels.shape[:2] == (2000, 1400)
    # the ERROR badge colour of the summary table is on screen (the page was laid out and painted)
    red = (np.abs(pixels.astype(int) - (0xc6, 0x28, 0x28)).sum(axis=2) < 30)
    assert red.sum() > 50
