"""The validation table (benchmarks/validation_table.py, docs/fe-model.md): every row inside its
thesis range, or within the tolerance the row states (its reason in the row's note and the docs)."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'benchmarks'))
from validation_table import GROWTH_GAPS, PEAK_GAPS, validation_rows  # noqa: E402


@pytest.fixture(scope='module')
def rows():
    return validation_rows()


def test_every_row_inside_its_thesis_range_or_stated_tolerance(rows):
    checked = [r for r in rows if r.values and not r.gap]
    assert len(checked) >= 30
    outside = [(r.quantity, r.values, r.lo, r.hi, r.tol) for r in checked if not r.inside()]
    assert not outside


def test_rows_not_reproduced_are_the_documented_ones_and_really_outside(rows):
    """A row marked not reproduced (PEAK_GAPS, reason in its note) is outside its range even with the
    tolerance: once the model reproduces it, this fails and the mark must go."""
    gaps = [r for r in rows if r.gap]
    assert len(gaps) == len(PEAK_GAPS) == 1
    assert all(not r.inside() for r in gaps)


def test_issue_21_rows_are_present_and_tolerances_at_most_15_percent(rows):
    names = [r.quantity for r in rows]
    for q in ('facing / trailing, first band GWPS, 28 km/h', 'facing / trailing, first band GWPS, 36 km/h',
              'GWPS increase 28->36 km/h, trailing, first band', 'GWPS increase 28->36 km/h, trailing, second band',
              'GWPS increase 28->36 km/h, facing, second band', 'GWPS peaks 150-800 Hz, 36 km/h trailing',
              'nominal facing, second band-2 position, 20-45 km/h',
              'nominal trailing, second band-2 position, 20-45 km/h'):
        assert q in names
    gaps = {f'GWPS increase 28->36 km/h, {d}, {b} band' for d, b in GROWTH_GAPS}
    assert len(gaps) == 1                     # the one row still missed by more than 15 %: docs say why
    for r in rows:
        if ('GWPS' in r.quantity or 'facing / trailing' in r.quantity) and r.quantity not in gaps:
            assert r.tol <= 0.15


def test_nominal_passages_have_one_band2_position_in_either_direction(rows):
    """The lead's decision on issue 21: a second band-2 position of a nominal passage is a model artefact
    (thesis 5.3.3: one position, its type-2 threshold 0.3 x gamma for both directions)."""
    for direction in ('facing', 'trailing'):
        row = next(r for r in rows if r.quantity == f'nominal {direction}, second band-2 position, 20-45 km/h')
        assert row.tol == 0.0 and row.hi == 0.3
        assert 0.0 <= row.values[0] < 0.3


def test_defect_rows_within_15_percent_or_checked_on_the_rule(rows):
    """Issue 21, the defect rows: the type-1 contact shift and impact position within 15 % of thesis
    3.3.2, and the type-2 peak at 28 km/h of 5.3.2 (1.8); the type-2 peak at 36 km/h, where the thesis
    gives no value, checked on the type-2 rule (>= 0.3, 5.3.3) without a tolerance; a type-2-only
    passage keeps the detector's crest on the landing."""
    by_name = {r.quantity.strip(): r for r in rows if r.quantity}
    for q in ('type 1 (serviced) impact position', 'type 1 shift of the initial contact',
              'type 2 second [460,650] peak, 28 km/h'):
        assert by_name[q].tol <= 0.15 and by_name[q].inside()
    t2 = by_name['type 2 second [460,650] peak, 36 km/h']
    assert t2.tol == 0.0 and t2.lo == 0.3 and t2.inside()
    crest = by_name['type 2 only, detector crest after the impact']
    assert crest.tol == 0.0 and crest.lo == 0.0 and crest.inside()
