"""NMEA decoding on the real receiver logs of the gpsd regression suite (corpus README)."""
import datetime as dt
import json
import math
import re
from functools import reduce
from pathlib import Path

import pynmea2
import pytest

from aba_acquisition import nmea

CORPUS = Path(__file__).resolve().parent / 'data' / 'nmea'   # gpsd logs, see data/nmea/README.md
LOGS = ['bt451.log', 'bu353s4.log', 'firefly-II.log', 'gp-320fw-2019-04-07-coldboot.log', 'hemi.log',
        'nl2008u.log', 'ublox-zed-f9p-nmea.log']


# -- independent readings of the corpus (no code under test) ----------------------------------
def raw_lines(name):
    return [line.rstrip(b'\r') for line in (CORPUS / name).read_bytes().split(b'\n')]


def xor_ok(s: str) -> bool:
    m = re.fullmatch(r'\$([^*$]*)\*([0-9A-Fa-f]{2})', s)
    return bool(m) and reduce(lambda a, c: a ^ ord(c), m.group(1), 0) == int(m.group(2), 16)


def valid_sentences(name):
    """Checksum-valid `$...*hh` sentences that end their line (gpsd drops a sentence that runs
    into the next `$` without a line end)."""
    out = []
    for line in raw_lines(name):
        if line.startswith(b'#') or b'$' not in line:
            continue
        for part in line.split(b'$')[-1:]:
            s = '$' + part.decode('latin-1').strip()
            if xor_ok(s):
                out.append(s)
    return out


def gpsd_echo(name):
    return [line.rstrip('\r\n') for line in (CORPUS / (name + '.chk')).read_text(errors='replace').splitlines()
            if line.startswith('$')]


def gpsd_tpv(name, triggers=None):
    """gpsd's TPV reports, optionally only those right after a sentence of a type in `triggers`."""
    out, last = [], ''
    for line in (CORPUS / (name + '.chk')).read_text(errors='replace').splitlines():
        if line.startswith('$'):
            last = line[3:6]
        elif line.startswith('{"class":"TPV"') and (triggers is None or last in triggers):
            out.append(json.loads(line))
    return out


def decode(name, chunk=None):
    d = nmea.NmeaDecoder()
    data = (CORPUS / name).read_bytes()
    if chunk is None:
        return d, d.feed(data)
    events = []
    for i in range(0, len(data), chunk):
        events += d.feed(data[i:i + chunk])
    return d, events


def of(events, cls):
    return [e for e in events if isinstance(e, cls)]


# -- tests ------------------------------------------------------------------------------------
def test_corpus_is_there():
    missing = [n for n in LOGS + [n + '.chk' for n in LOGS] if not (CORPUS / n).is_file()]
    assert not missing, f'NMEA corpus files missing in {CORPUS}: {missing}'


@pytest.mark.parametrize('name', LOGS)
def test_accepts_exactly_the_checksummed_sentences_gpsd_accepted(name):
    """gpsd's echo lists the sentences it accepted; those with a checksum are ours."""
    d, _ = decode(name)
    echoed = [s for s in gpsd_echo(name) if re.search(r'\*[0-9A-Fa-f]{2}$', s)]
    assert d.stats.valid == len(echoed) == len(valid_sentences(name))
    assert sorted(valid_sentences(name)) == sorted(echoed)
    non_empty = [line for line in raw_lines(name) if line]
    assert d.stats.lines == len(non_empty)
    assert d.stats.comment == sum(line.startswith(b'#') for line in non_empty)
    assert d.stats.sentences == sum(line.count(b'$') for line in non_empty if not line.startswith(b'#'))
    assert d.stats.sentences == (d.stats.valid + d.stats.bad_checksum + d.stats.no_checksum + d.stats.binary
                                 + d.stats.collided)


def test_firefly_every_gga_fails_its_checksum_and_rmc_takes_over():
    d, events = decode('firefly-II.log')
    n_gga = sum(b'GGA' in line for line in raw_lines('firefly-II.log'))
    assert n_gga == 23 and d.stats.bad_checksum == n_gga and d.stats.used['GGA'] == 0
    fixes = of(events, nmea.GpsFix)
    assert fixes and all(f.sentence == 'RMC' for f in fixes)
    assert all(f.status == nmea.STATUS_FIX and math.isnan(f.altitude_m) for f in fixes)
    assert len(fixes) == d.stats.used['RMC'] - 1          # from the second RMC without a GGA


def test_firefly_gga_with_fixed_checksum_and_empty_quality_is_counted_not_fatal():
    lines = []
    for line in raw_lines('firefly-II.log'):
        text = line.decode('ascii')
        if 'GGA' in text:
            text = nmea.with_checksum(text[1:text.index('*')])
        lines.append(text)
    d = nmea.NmeaDecoder()
    events = d.feed(('\r\n'.join(lines) + '\r\n').encode())
    assert d.stats.bad_checksum == 0 and d.stats.parse_error == 23
    assert of(events, nmea.GpsFix)                        # the RMC fixes still come through


def test_gp320fw_torture_counts():
    d, events = decode('gp-320fw-2019-04-07-coldboot.log')
    s = d.stats
    assert s.bad_checksum > 30 and s.no_checksum > 5 and s.binary >= 1 and s.garbage >= 2
    assert s.collided == 5                                # README: 5 lines with two sentences
    assert s.ignored['PLCS'] == 0                         # its $PLCS line has no checksum
    fixes = of(events, nmea.GpsFix)
    assert any(f.status == nmea.STATUS_NO_FIX for f in fixes)
    for f in fixes:
        if f.status == nmea.STATUS_NO_FIX:
            assert math.isnan(f.latitude_deg) and math.isnan(f.longitude_deg)


@pytest.mark.parametrize('name', LOGS)
def test_fix_positions_match_the_log_and_gpsd_tpv(name):
    """Every fix is the position of its own GGA/RMC; every gpsd TPV position (lat, lon, altHAE)
    is one of our fixes (gpsd reports once per cycle, so at 2 Hz it has fewer)."""
    _, events = decode(name)
    own = {}
    for s in valid_sentences(name):
        if s[3:6] in ('GGA', 'RMC'):
            m = pynmea2.parse(s)
            if m.lat and m.lon:
                own.setdefault((s[3:6], m.timestamp), (m.latitude, m.longitude))
    good = [f for f in of(events, nmea.GpsFix) if f.status != nmea.STATUS_NO_FIX]
    for f in good:
        assert (f.latitude_deg, f.longitude_deg) == pytest.approx(own[(f.sentence, f.utc_time)], abs=1e-9)
    # GLL, which we do not use, gave bt451 one early position: only GGA/RMC-triggered reports
    tpv = [t for t in gpsd_tpv(name, ('GGA', 'RMC')) if t.get('mode', 0) >= 2 and 'lat' in t]
    assert tpv or name == 'hemi.log'
    for t in tpv:
        match = [f for f in good if abs(t['lat'] - f.latitude_deg) < 1e-7 and abs(t['lon'] - f.longitude_deg) < 1e-7]
        assert match, f'{name}: gpsd position {t} missing'
        if 'altHAE' in t:
            assert any(abs(f.altitude_m - t['altHAE']) < 1e-3 for f in match if f.sentence == 'GGA')


def test_hemi_zero_satellites_is_no_fix_like_gpsd():
    _, events = decode('hemi.log')
    fixes = [f for f in of(events, nmea.GpsFix)]
    assert [f.status != nmea.STATUS_NO_FIX for f in fixes].count(True) == \
        sum(t.get('mode', 0) >= 2 for t in gpsd_tpv('hemi.log'))


@pytest.mark.parametrize('name', LOGS)
def test_fix_times_and_dates_match_the_log(name):
    _, events = decode(name)
    gga = [pynmea2.parse(s) for s in valid_sentences(name) if s[3:6] == 'GGA']
    fixes = [f for f in of(events, nmea.GpsFix) if f.sentence == 'GGA']
    assert [f.utc_time for f in fixes] == [g.timestamp for g in gga if g.gps_qual is not None]
    dated = {}
    for s in valid_sentences(name):
        m = pynmea2.parse(s)
        if s[3:6] == 'RMC' and m.datestamp and m.timestamp:
            dated[m.timestamp] = m.datestamp
        if s[3:6] == 'ZDA' and m.year and m.timestamp:
            dated[m.timestamp] = dt.date(int(m.year), int(m.month), int(m.day))
    checked = 0
    for f in of(events, nmea.GpsFix):
        if f.utc is not None and f.utc_time in dated:
            assert f.utc.date() == dated[f.utc_time] and f.utc.timetz() == f.utc_time
            checked += 1
    if dated and name != 'gp-320fw-2019-04-07-coldboot.log':
        assert checked > 0


def test_hemi_empty_fields_give_no_fix_with_nan():
    d, events = decode('hemi.log')
    fixes = of(events, nmea.GpsFix)
    assert len(fixes) == 215 and d.stats.parse_error == 0
    no_fix = [f for f in fixes if f.status == nmea.STATUS_NO_FIX]
    assert len(no_fix) >= 194                             # quality 0, and quality 1 with 0 satellites
    assert all(math.isnan(f.latitude_deg) and math.isnan(f.altitude_m) for f in no_fix)
    assert d.stats.ignored['HDT'] == 215


def test_ublox_talkers_and_gst_covariance():
    d, events = decode('ublox-zed-f9p-nmea.log')
    assert d.stats.ignored['GSV'] == sum(s[3:6] == 'GSV' for s in valid_sentences('ublox-zed-f9p-nmea.log'))
    talkers = {s[1:3] for s in valid_sentences('ublox-zed-f9p-nmea.log')}
    assert {'GN', 'GP', 'GL', 'GA', 'GB'} <= talkers
    fixes = of(events, nmea.GpsFix)
    assert all(f.talker == 'GN' for f in fixes)
    assert all(f.service & nmea.SERVICE_GALILEO and f.service & nmea.SERVICE_COMPASS for f in fixes)
    gst = [pynmea2.parse(s) for s in valid_sentences('ublox-zed-f9p-nmea.log') if 'GST' in s[:6]]
    # GST follows GGA in each epoch: fix k uses the GST of epoch k - 1
    assert fixes[0].covariance_type == nmea.COV_APPROXIMATED
    for f, g in zip(fixes[1:], gst):
        assert f.covariance_type == nmea.COV_DIAGONAL_KNOWN
        assert f.covariance_enu_m2 == pytest.approx((float(g.std_dev_longitude) ** 2,
                                                     float(g.std_dev_latitude) ** 2,
                                                     float(g.std_dev_altitude) ** 2))


def test_hdop_covariance_uses_uere():
    d = nmea.NmeaDecoder(uere_m=3.0)
    fix = of(d.feed(b'$GPGGA,030719.000,3747.0873,S,17518.8938,E,1,08,1.1,59.9,M,23.7,M,,0000*7D\n'),
             nmea.GpsFix)[0]
    assert fix.covariance_type == nmea.COV_APPROXIMATED
    assert fix.covariance_enu_m2 == pytest.approx(((1.1 * 3) ** 2, (1.1 * 3) ** 2, (2 * 1.1 * 3) ** 2))
    assert fix.altitude_m == pytest.approx(59.9 + 23.7)
    with pytest.raises(ValueError):
        nmea.NmeaDecoder(uere_m=0.0)


def test_bt451_backward_utc_jump_kept_in_order():
    _, events = decode('bt451.log')
    times = [f.utc_time for f in of(events, nmea.GpsFix) if f.utc_time is not None]
    assert any(b < a for a, b in zip(times, times[1:]))
    vel = of(events, nmea.GpsVelocity)
    assert max(v.speed_mps for v in vel) > 10.0          # the car at ~30 kn


@pytest.mark.parametrize('chunk', [1, 7, 100])
def test_chunking_does_not_change_the_result(chunk):
    d1, whole = decode('gp-320fw-2019-04-07-coldboot.log')
    d2, parts = decode('gp-320fw-2019-04-07-coldboot.log', chunk)
    assert repr(parts) == repr(whole) and d1.stats.as_dict() == d2.stats.as_dict()


def test_lf_and_crlf_give_the_same_fixes():
    text = (CORPUS / 'bu353s4.log').read_bytes().replace(b'\r\n', b'\n')
    a = nmea.NmeaDecoder().feed(text)
    b = nmea.NmeaDecoder().feed(text.replace(b'\n', b'\r\n'))
    assert repr(a) == repr(b) and of(a, nmea.GpsFix)


def test_unknown_types_are_bounded_and_long_lines_dropped():
    d = nmea.NmeaDecoder()
    d.feed(b''.join(nmea.with_checksum(f'GPX{i:02d},1').encode() + b'\n' for i in range(100)))
    assert sum(d.stats.ignored.values()) == 100 and len(d.stats.ignored) <= d.MAX_IGNORED_TYPES + 1
    d.feed(b'$' + b'A' * 5000)
    d.feed(b'B' * 5000 + b'\n')            # the rest of the same line
    assert d.stats.too_long == 1 and len(d._partial) == 0


@pytest.mark.parametrize('lat,lon', [(52.0, 4.3), (-45.8775655, 170.500111), (0.5, -179.99999999),
                                     (51.99999999999, -0.0000001)])
def test_formatted_sentences_round_trip(lat, lon):
    utc = dt.datetime(2024, 5, 1, 23, 59, 59, 500000, tzinfo=dt.UTC)
    lines = nmea.format_sentences(utc, lat, lon, 45.25, 21.0, 123.4, geoid_separation_m=43.1,
                                  std_enu_m=(1.2, 0.8, 2.5))
    for s in lines:
        pynmea2.parse(s, check=True)
        assert xor_ok(s)
    d = nmea.NmeaDecoder()
    events = d.feed(('\r\n'.join(lines) + '\r\n').encode())
    fix = of(events, nmea.GpsFix)[0]
    assert fix.latitude_deg == pytest.approx(lat, abs=1e-7) and fix.longitude_deg == pytest.approx(lon, abs=1e-7)
    assert fix.altitude_m == pytest.approx(45.25, abs=1e-3) and fix.utc == utc
    assert fix.covariance_type == nmea.COV_DIAGONAL_KNOWN
    assert fix.covariance_enu_m2 == pytest.approx((1.2 ** 2, 0.8 ** 2, 2.5 ** 2))
    vel = of(events, nmea.GpsVelocity)[-1]
    assert vel.speed_mps == pytest.approx(21.0, abs=1e-3) and vel.course_deg == pytest.approx(123.4)
    assert of(events, nmea.GpsTime)[0].utc == utc


@pytest.mark.parametrize('talker,service', [('GP', nmea.SERVICE_GPS), ('GL', nmea.SERVICE_GLONASS),
                                            ('GA', nmea.SERVICE_GALILEO), ('GB', nmea.SERVICE_COMPASS),
                                            ('BD', nmea.SERVICE_COMPASS)])
def test_single_constellation_talkers(talker, service):
    utc = dt.datetime(2024, 5, 1, 10, 0, 0, tzinfo=dt.UTC)
    d = nmea.NmeaDecoder()
    events = d.feed(''.join(s + '\n' for s in nmea.format_sentences(utc, 10.0, 20.0, 5.0, 3.0, 45.0,
                                                                    talker=talker)).encode())
    fix = of(events, nmea.GpsFix)[0]
    assert fix.talker == talker and fix.service == service and fix.status == nmea.STATUS_FIX
    assert d.stats.used['GGA'] == 1 and d.stats.used['RMC'] == 1
