"""The documentation stands alone and stays true: generated parameter tables match the nodes'
declarations, links resolve inside the repository, and nothing names a path outside it."""
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOOL = ROOT / 'tools' / 'param_docs.py'


def run_tool(*args):
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True, timeout=120)


def test_parameter_tables_are_up_to_date():
    r = run_tool('--check')
    assert r.returncode == 0, r.stderr


def test_a_stale_table_and_an_undocumented_node_are_reported(tmp_path):
    docs = tmp_path / 'docs'
    shutil.copytree(ROOT / 'docs', docs)
    page = docs / 'localizer.md'
    text = page.read_text()
    assert '| `rearm_m` | float | `30.0` |' in text
    page.write_text(text.replace('| `rearm_m` | float | `30.0` |', '| `rearm_m` | float | `31.0` |'))
    gps = docs / 'acquisition.md'
    gps.write_text(re.sub(r'<!-- BEGIN PARAMS aba_acquisition.gps_node -->'
                          r'.*?<!-- END PARAMS aba_acquisition.gps_node -->',
                          '', gps.read_text(), flags=re.S))
    r = run_tool('--check', '--docs', str(docs))
    assert r.returncode == 1
    assert 'localizer.md: parameter table out of date' in r.stderr
    assert 'aba_acquisition.gps_node declares PARAMS but no docs page shows them' in r.stderr
    # without --check the tool rewrites the stale table to the declared default
    assert run_tool('--docs', str(docs)).returncode == 1   # the gps node is still missing
    assert '| `rearm_m` | float | `30.0` |' in page.read_text()


def test_field_comments_describe_the_localizer_parameters():
    from crossing_detector.localizer_node import PARAMS
    desc = {p.name: p.description for p in PARAMS}
    assert desc['rearm_m'] == 'a crossing fires again only after the antenna left it'
    assert desc['fusion.gate_probability'] == 'chi-square gate of every update'


def test_readme_is_short_and_every_link_resolves():
    readme = ROOT / 'README.md'
    assert len(readme.read_bytes()) <= 12 * 1024
    for page in [readme, *sorted((ROOT / 'docs').glob('*.md'))]:
        for target in re.findall(r'\]\(([^)#\s]+)(?:#[^)]*)?\)', page.read_text()):
            if '://' in target:
                continue
            assert (page.parent / target).exists(), f'{page.name}: broken link {target}'


def test_nothing_names_a_path_outside_the_repository():
    files = subprocess.run(['git', 'ls-files'], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    outside = re.compile(r'\.\./shared|/work/shared|shared/(corpus|notes|seed)')
    hits = []
    for name in files:
        path = ROOT / name
        if path.suffix not in ('.py', '.md', '.sh', '.yaml', '.in', '.cfg', '.txt') and path.name != 'Makefile':
            continue
        if outside.search(path.read_text(errors='replace')) and path != Path(__file__).resolve():
            hits.append(name)
    assert hits == []
