"""Crossing register loader: CSV and GeoJSON, invalid rows reported by line/feature and skipped."""
import json

import pytest

from crossing_detector.register import Crossing, load_register, write_csv

HEADER = 'id,type,lat,lon,heading_deg,nose_side,track\n'


def test_csv_valid_rows_and_optional_track(tmp_path):
    p = tmp_path / 'reg.csv'
    p.write_text(HEADER + 'W1,54E1-1:9,52.01,4.36,87.5,left,T1\n'
                 'W2,60E1-1:15,52.02,4.37,267.5,RIGHT,\n')
    reg = load_register(p)
    assert [c.id for c in reg.crossings] == ['W1', 'W2']
    assert reg.crossings[0] == Crossing('W1', '54E1-1:9', 52.01, 4.36, 87.5, 'left', 'T1')
    assert reg.crossings[1].nose_side == 'right' and reg.crossings[1].track == ''
    assert reg.warnings == []


def test_csv_without_track_column(tmp_path):
    p = tmp_path / 'reg.csv'
    p.write_text('id,type,lat,lon,heading_deg,nose_side\nA,54E1-1:9,52,4,370,left\n')
    reg = load_register(p)
    assert reg.crossings[0].heading_deg == pytest.approx(10.0)   # wrapped into [0, 360)


def test_csv_invalid_rows_are_reported_with_line_numbers_and_skipped(tmp_path):
    p = tmp_path / 'reg.csv'
    p.write_text(HEADER
                 + 'OK1,54E1-1:9,52.0,4.3,90,left,\n'       # line 2
                 + 'BAD1,54E1-1:9,95.0,4.3,90,left,\n'      # line 3: latitude out of range
                 + 'BAD2,54E1-1:9,52.0,abc,90,left,\n'      # line 4: lon not a number
                 + 'BAD3,54E1-1:9,52.0,4.3,90,middle,\n'    # line 5: nose side
                 + '\n'                                     # line 6: blank, ignored
                 + ',54E1-1:9,52.0,4.3,90,left,\n'          # line 7: no id
                 + 'OK1,54E1-1:9,52.1,4.3,90,left,\n'       # line 8: duplicate id
                 + 'OK2,UNKNOWN-TYPE,52.0,4.4,nan,left,\n'  # line 9: heading not finite
                 + 'OK3,UNKNOWN-TYPE,52.0,4.4,45,right,\n') # line 10: unknown type is fine
    reg = load_register(p)
    assert [c.id for c in reg.crossings] == ['OK1', 'OK3']
    text = '\n'.join(reg.warnings)
    for line, what in ((3, 'lat'), (4, 'lon'), (5, 'nose_side'), (7, 'id'), (8, 'already defined'),
                       (9, 'heading_deg')):
        assert any(f'line {line}:' in w and what in w for w in reg.warnings), (line, text)
    assert len(reg.warnings) == 6


def test_csv_missing_column_is_an_error(tmp_path):
    p = tmp_path / 'reg.csv'
    p.write_text('id,type,lat,lon,nose_side\nA,t,52,4,left\n')
    with pytest.raises(ValueError, match='heading_deg'):
        load_register(p)


@pytest.mark.parametrize('text', ['', HEADER, HEADER + 'X,t,99,4,0,left,\n'])
def test_register_without_valid_row_is_an_error(tmp_path, text):
    p = tmp_path / 'reg.csv'
    p.write_text(text)
    with pytest.raises(ValueError, match='no valid crossing|empty'):
        load_register(p)


def test_geojson_valid_and_invalid_features(tmp_path):
    def point(lon, lat, **props):
        return {'type': 'Feature', 'geometry': {'type': 'Point', 'coordinates': [lon, lat]}, 'properties': props}
    doc = {'type': 'FeatureCollection', 'features': [
        point(4.36, 52.01, id='G1', type='54E1-1:9', heading_deg=87.5, nose_side='left', track='T1'),
        {'type': 'Feature', 'geometry': {'type': 'LineString', 'coordinates': [[4, 52], [4.1, 52]]},
         'properties': {'id': 'L'}},
        point(4.37, 52.02, id='G3', type='54E1-1:9', heading_deg='east', nose_side='left'),
        point(4.38, 52.03, id='G4', type='54E1-1:9', heading_deg=10, nose_side='right'),
    ]}
    p = tmp_path / 'reg.geojson'
    p.write_text(json.dumps(doc))
    reg = load_register(p)
    assert [c.id for c in reg.crossings] == ['G1', 'G4']
    assert reg.crossings[0].lat_deg == 52.01 and reg.crossings[0].lon_deg == 4.36   # [lon, lat] order
    assert any('feature 1' in w and 'Point' in w for w in reg.warnings)
    assert any('feature 2' in w and 'heading_deg' in w for w in reg.warnings)


def test_geojson_detected_by_content_and_bad_json(tmp_path):
    p = tmp_path / 'register.txt'
    p.write_text(json.dumps({'type': 'FeatureCollection', 'features': [
        {'type': 'Feature', 'geometry': {'type': 'Point', 'coordinates': [4.0, 52.0]},
         'properties': {'id': 'A', 'type': 't', 'heading_deg': 0, 'nose_side': 'left'}}]}))
    assert load_register(p).crossings[0].id == 'A'
    bad = tmp_path / 'bad.geojson'
    bad.write_text('{"type": "FeatureCollection", "features": [')
    with pytest.raises(ValueError, match='not valid JSON'):
        load_register(bad)
    empty = tmp_path / 'empty.geojson'
    empty.write_text('{"type": "FeatureCollection", "features": []}')
    with pytest.raises(ValueError, match='no valid crossing'):
        load_register(empty)


def test_write_csv_round_trip(tmp_path):
    crossings = [Crossing('R1', '54E1-1:9', 52.123456789, 4.987654321, 123.456, 'right', 'main'),
                 Crossing('R2', '60E1-1:12', -33.9, 151.2, 0.0, 'left')]
    p = tmp_path / 'out.csv'
    write_csv(crossings, p)
    assert load_register(p).crossings == tuple(crossings)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match='cannot read'):
        load_register(tmp_path / 'nope.csv')
