"""NMEA-0183 stream decoding to plain dataclasses, and sentence formatting; ROS-free.

The GPS antenna on the coach roof records the train position (thesis 4.2.1, 5.2.1). The
decoder turns a byte stream from a receiver into `GpsFix`, `GpsVelocity` and `GpsTime`
events and counts every line it could not use, by reason, so that bad input is reported and
never crashes the caller:

* lines are split on LF with an optional CR; `#` lines (gpsd log headers, never sent by a
  receiver) are skipped and counted as `comment`; bytes that are not ASCII (NUL padding,
  UTF-8) make a sentence ``binary``;
* two sentences run together (``...*1E$GPRMC,...``) are split at each ``$``; a sentence not
  ended by the line end is ``collided`` and dropped even with a correct checksum (as gpsd
  does), the last one is checked; text before the first ``$`` is ``garbage``;
* a sentence must end in ``*hh``: without it ``no_checksum``, with a wrong XOR ``bad_checksum``
  (checksum first, as gpsd does: a GGA with a corrupt checksum is dropped before its fields
  are read);
* valid sentences of types the decoder does not use are counted per type (``ignored``);
  fields pynmea2 cannot parse give ``parse_error``.

Conventions (after nmea_navsat_driver where sensible):

* a fix comes from every GGA; when the stream has no usable GGA (two RMC in a row without
  a GGA in between, e.g. firefly-II whose GGA all fail the checksum) from RMC, with altitude
  unknown;
* status from the GGA quality: 0 -> NO_FIX, 1/6 -> FIX, 2 -> SBAS_FIX (DGPS), 4/5 -> GBAS_FIX
  (RTK); a GGA that reports 0 satellites used is no fix whatever its quality (as gpsd: the
  Hemisphere log does this); RMC status V -> NO_FIX. With NO_FIX, latitude, longitude and
  altitude are NaN;
* altitude is ellipsoidal (WGS84): GGA altitude above MSL + geoid separation (gpsd altHAE);
* covariance (East, North, Up, m^2): from the latest GST of the last `GST_MAX_AGE_S` when
  present (``DIAGONAL_KNOWN``), else from HDOP: (HDOP * UERE)^2 horizontally and
  (2 * HDOP * UERE)^2 vertically (``APPROXIMATED``, the nmea_navsat_driver rule); UERE (the
  user-equivalent range error) defaults to `DEFAULT_UERE_M` = 4 m, the driver's value for an
  autonomous fix;
* velocity from VTG, or from RMC when the stream has no VTG; course unknown (stationary
  receivers leave it empty) gives NaN course;
* impossible values are not passed on as a fix (the XOR checksum lets 1 random corruption in
  256 through): a latitude outside [-90, 90] deg, a longitude outside [-180, 180] deg, an HDOP
  that is not > 0, an MSL altitude outside `ALTITUDE_RANGE_M` turn the fix into NO_FIX (NaN
  position, `GpsFix.invalid` says why); a speed outside [0, `MAX_SPEED_MPS`] drops the velocity,
  a course outside [0, 360] deg makes it unknown, a negative GST deviation drops the GST. Each
  is counted by reason in `DecoderStats.invalid`;
* the date comes from the latest RMC or ZDA; a GGA time is combined with it (across midnight
  by the nearer day). Times are never compared with gpsd's `.chk` (it adds 1024 weeks).
"""
from __future__ import annotations

import datetime as dt
import math
import re
from collections import Counter
from dataclasses import dataclass, field
from functools import reduce

import pynmea2

# sensor_msgs/NavSatStatus values (kept here so the core needs no ROS)
STATUS_NO_FIX, STATUS_FIX, STATUS_SBAS_FIX, STATUS_GBAS_FIX = -1, 0, 1, 2
SERVICE_GPS, SERVICE_GLONASS, SERVICE_COMPASS, SERVICE_GALILEO = 1, 2, 4, 8
COV_UNKNOWN, COV_APPROXIMATED, COV_DIAGONAL_KNOWN = 0, 1, 2

DEFAULT_UERE_M = 4.0
GST_MAX_AGE_S = 2.0
KNOT_MPS = 1852.0 / 3600.0
MAX_LINE_BYTES = 1024          # NMEA caps a sentence at 82 characters; longer is garbage
#: what a civil GNSS receiver can report (the COCOM export limits: 18 km altitude, 515 m/s)
ALTITUDE_RANGE_M = (-1000.0, 18000.0)   # MSL; the lowest land is -430 m
MAX_SPEED_MPS = 515.0
INVALID_REASONS = ('latitude', 'longitude', 'hdop', 'altitude', 'speed', 'course', 'gst')

GGA_STATUS = {0: STATUS_NO_FIX, 1: STATUS_FIX, 2: STATUS_SBAS_FIX, 3: STATUS_FIX,
              4: STATUS_GBAS_FIX, 5: STATUS_GBAS_FIX, 6: STATUS_FIX, 7: STATUS_NO_FIX,
              8: STATUS_NO_FIX, 9: STATUS_SBAS_FIX}
TALKER_SERVICE = {'GP': SERVICE_GPS, 'GL': SERVICE_GLONASS, 'GA': SERVICE_GALILEO,
                  'GB': SERVICE_COMPASS, 'BD': SERVICE_COMPASS,
                  'GN': SERVICE_GPS | SERVICE_GLONASS | SERVICE_GALILEO | SERVICE_COMPASS}
USED_TYPES = ('GGA', 'RMC', 'VTG', 'GSA', 'GST', 'ZDA')
_SENTENCE = re.compile(r'^\$([A-Z0-9]{2,6}),[\x20-\x7e]*\*([0-9A-Fa-f]{2})$')
NAN = float('nan')


@dataclass(frozen=True)
class GpsFix:
    """One position solution (the content of a NavSatFix)."""

    sentence: str                       # 'GGA' or 'RMC'
    talker: str
    utc_time: dt.time | None            # time of day of the solution
    utc: dt.datetime | None             # full UTC time when the date is known
    latitude_deg: float
    longitude_deg: float
    altitude_m: float                   # ellipsoidal (WGS84) = MSL + geoid separation; NaN unknown
    altitude_msl_m: float
    geoid_separation_m: float
    quality: int                        # GGA fix quality, -1 for RMC
    status: int                         # STATUS_*
    service: int                        # SERVICE_* bit mask from the talker
    hdop: float
    satellites: int
    covariance_enu_m2: tuple[float, float, float]
    covariance_type: int                # COV_*
    invalid: str = ''                   # why a reported fix was turned into NO_FIX (INVALID_REASONS)


@dataclass(frozen=True)
class GpsVelocity:
    sentence: str
    utc_time: dt.time | None
    speed_mps: float
    course_deg: float                   # true course over ground, clockwise from north; NaN unknown


@dataclass(frozen=True)
class GpsTime:
    """A full UTC time from a sentence that carries the date (RMC, ZDA)."""

    sentence: str
    utc: dt.datetime


@dataclass
class DecoderStats:
    lines: int = 0
    comment: int = 0
    sentences: int = 0                  # candidate sentences (each `$...`)
    valid: int = 0                      # checksum correct
    bad_checksum: int = 0
    no_checksum: int = 0
    binary: int = 0
    collided: int = 0
    garbage: int = 0
    too_long: int = 0
    parse_error: int = 0
    used: Counter = field(default_factory=Counter)      # by sentence type
    invalid: Counter = field(default_factory=Counter)   # impossible values, by INVALID_REASONS
    ignored: Counter = field(default_factory=Counter)   # valid but not used, by type (bounded)

    @property
    def rejected(self) -> int:
        return (self.bad_checksum + self.no_checksum + self.binary + self.collided + self.garbage
                + self.too_long)

    def as_dict(self) -> dict[str, int]:
        out = {k: getattr(self, k) for k in ('lines', 'comment', 'sentences', 'valid', 'bad_checksum',
                                             'no_checksum', 'binary', 'collided', 'garbage', 'too_long',
                                             'parse_error')}
        out['ignored'] = sum(self.ignored.values())
        out['invalid'] = sum(self.invalid.values())
        out.update({f'invalid_{reason}': self.invalid[reason] for reason in INVALID_REASONS})
        return out


def checksum(body: str) -> int:
    """XOR of the characters between `$` and `*`."""
    return reduce(lambda acc, ch: acc ^ ord(ch), body, 0)


def _float(value, default: float = NAN) -> float:
    try:
        return float(value) if value not in (None, '') else default
    except (TypeError, ValueError):
        return default


def _int(value, default: int = 0) -> int:
    try:
        return int(value) if value not in (None, '') else default
    except (TypeError, ValueError):
        return default


def fix_problem(latitude_deg: float, longitude_deg: float, hdop: float = NAN,
                altitude_msl_m: float = NAN) -> str:
    """'' for a possible fix, else the first impossible value (INVALID_REASONS); NaN = not given."""
    if not -90.0 <= latitude_deg <= 90.0:
        return 'latitude'
    if not -180.0 <= longitude_deg <= 180.0:
        return 'longitude'
    if not (math.isnan(hdop) or hdop > 0.0):
        return 'hdop'
    if not (math.isnan(altitude_msl_m) or ALTITUDE_RANGE_M[0] <= altitude_msl_m <= ALTITUDE_RANGE_M[1]):
        return 'altitude'
    return ''


def _lat_lon(msg) -> tuple[float, float]:
    if not msg.lat or not msg.lon:
        return NAN, NAN
    return float(msg.latitude), float(msg.longitude)


SENTENCE_VERDICTS = ('valid', 'bad_checksum', 'no_checksum', 'binary', 'collided')


def classify_sentence(text: bytes) -> str:
    """Verdict on one candidate sentence starting with `$`: valid, bad_checksum, no_checksum
    or binary (bytes outside printable ASCII)."""
    text = text.strip(b' \t\r')
    if any(not (0x20 <= c < 0x7f) for c in text):
        return 'binary'
    m = _SENTENCE.match(text.decode('ascii'))
    if m is None:
        return 'no_checksum'
    star = text.rindex(b'*')
    return 'valid' if checksum(text[1:star].decode('ascii')) == int(m.group(2), 16) else 'bad_checksum'


def classify_line(raw: bytes) -> list[tuple[str, str]]:
    """Frame one line into (verdict, text) pairs: 'comment' (`#` line), 'too_long',
    'garbage' (text before the first `$`), 'collided' for each `$` sentence followed by another
    on the same line, and the verdict on the last one (`classify_sentence`); an empty line
    gives []. Text is '' unless the verdict is valid."""
    raw = raw.rstrip(b'\r')
    if not raw:
        return []
    if raw.startswith(b'#'):
        return [('comment', '')]
    if len(raw) > MAX_LINE_BYTES:
        return [('too_long', '')]
    head, *parts = raw.split(b'$')
    out = [('garbage', '')] if head.strip(b'\x00 \t') else []
    out += [('collided', '')] * (len(parts) - 1)
    for part in parts[-1:]:
        verdict = classify_sentence(b'$' + part)
        out.append((verdict, ('$' + part.decode('ascii')).strip() if verdict == 'valid' else ''))
    return out


class NmeaDecoder:
    """Stateful decoder of an NMEA byte stream (see module docstring); memory is bounded."""

    MAX_IGNORED_TYPES = 32

    def __init__(self, uere_m: float = DEFAULT_UERE_M) -> None:
        if not uere_m > 0:
            raise ValueError(f'uere_m must be > 0, got {uere_m}')
        self.uere_m = float(uere_m)
        self.stats = DecoderStats()
        self._partial = b''
        self._discarding = False
        self._date: dt.date | None = None
        self._date_tod: dt.time | None = None
        self._gst: tuple[dt.time | None, tuple[float, float, float]] | None = None
        self._rmc_since_gga = 0
        self._vtg_seen = False
        self._last_time_utc: dt.datetime | None = None

    # -- bytes -> sentences ---------------------------------------------------------------
    def feed(self, data: bytes) -> list[GpsFix | GpsVelocity | GpsTime]:
        """Decode `data` (any chunking); returns the events of the complete lines in it."""
        if self._discarding:        # the rest of a line already counted too long
            end = data.find(b'\n')
            if end < 0:
                return []
            data, self._discarding = data[end + 1:], False
        buf = self._partial + data
        *lines, self._partial = buf.split(b'\n')
        if len(self._partial) > MAX_LINE_BYTES:     # counted once per line, however many reads
            self.stats.lines += 1
            self.stats.too_long += 1
            self._partial, self._discarding = b'', True
        events: list = []
        for raw in lines:
            events.extend(self.feed_line(raw))
        return events

    def feed_line(self, raw: bytes) -> list[GpsFix | GpsVelocity | GpsTime]:
        """Decode one line (without its LF; a trailing CR is accepted)."""
        verdicts = classify_line(raw)
        if verdicts:
            self.stats.lines += 1
        events: list = []
        for verdict, text in verdicts:
            if verdict in SENTENCE_VERDICTS:
                self.stats.sentences += 1
            setattr(self.stats, verdict, getattr(self.stats, verdict) + 1)
            if verdict == 'valid':
                events.extend(self._sentence(text))
        return events

    def _sentence(self, text: str) -> list:
        address = text[1:text.index(',')]
        stype = address[2:] if not address.startswith('P') else address
        if stype not in USED_TYPES:
            key = stype if (stype in self.stats.ignored
                            or len(self.stats.ignored) < self.MAX_IGNORED_TYPES) else 'other'
            self.stats.ignored[key] += 1
            return []
        try:
            msg = pynmea2.parse(text, check=True)
            events = getattr(self, '_on_' + stype.lower())(msg, address[:2])
        except (pynmea2.ParseError, ValueError, TypeError, AttributeError):
            self.stats.parse_error += 1
            return []
        self.stats.used[stype] += 1
        return events

    # -- per sentence type ----------------------------------------------------------------
    def _full_utc(self, tod: dt.time | None) -> dt.datetime | None:
        if tod is None or self._date is None:
            return None
        day = self._date
        if self._date_tod is not None:
            delta = (tod.hour * 3600 + tod.minute * 60 + tod.second) - (
                self._date_tod.hour * 3600 + self._date_tod.minute * 60 + self._date_tod.second)
            if delta < -43200:
                day += dt.timedelta(days=1)
            elif delta > 43200:
                day -= dt.timedelta(days=1)
        return dt.datetime.combine(day, tod.replace(tzinfo=None), tzinfo=dt.UTC)

    def _set_date(self, date: dt.date, tod: dt.time | None, sentence: str) -> list:
        self._date, self._date_tod = date, tod
        utc = self._full_utc(tod)
        if utc is None or utc == self._last_time_utc:
            return []
        self._last_time_utc = utc
        return [GpsTime(sentence=sentence, utc=utc)]

    def _covariance(self, tod: dt.time | None, hdop: float) -> tuple[tuple[float, float, float], int]:
        if self._gst is not None and tod is not None and self._gst[0] is not None:
            age = abs(_seconds(tod) - _seconds(self._gst[0]))
            age = min(age, 86400 - age)
            if age <= GST_MAX_AGE_S:
                return self._gst[1], COV_DIAGONAL_KNOWN
        if math.isfinite(hdop):
            h = (hdop * self.uere_m) ** 2
            return (h, h, 4.0 * h), COV_APPROXIMATED
        return (NAN, NAN, NAN), COV_UNKNOWN

    def _on_gga(self, msg, talker: str) -> list:
        quality = _int(msg.gps_qual, -1)
        if msg.gps_qual in (None, ''):
            raise ValueError('GGA without fix quality')
        self._rmc_since_gga = 0
        status = GGA_STATUS.get(quality, STATUS_NO_FIX)
        lat, lon = _lat_lon(msg)
        alt_msl, sep = _float(msg.altitude), _float(msg.geo_sep)
        satellites = _int(msg.num_sats, -1)
        hdop = _float(msg.horizontal_dil)
        invalid = ''
        if status != STATUS_NO_FIX and satellites != 0 and math.isfinite(lat) and math.isfinite(lon):
            invalid = self._invalid(fix_problem(lat, lon, hdop, alt_msl))
        if invalid or status == STATUS_NO_FIX or satellites == 0 or not (math.isfinite(lat) and math.isfinite(lon)):
            status, lat, lon, alt_msl = STATUS_NO_FIX, NAN, NAN, NAN
        cov, cov_type = self._covariance(msg.timestamp, hdop if not invalid else NAN)
        return [GpsFix(sentence='GGA', talker=talker, utc_time=msg.timestamp,
                       utc=self._full_utc(msg.timestamp), latitude_deg=lat, longitude_deg=lon,
                       altitude_m=alt_msl + (sep if math.isfinite(sep) else 0.0),
                       altitude_msl_m=alt_msl, geoid_separation_m=sep, quality=quality, status=status,
                       service=TALKER_SERVICE.get(talker, SERVICE_GPS), hdop=hdop,
                       satellites=max(satellites, 0), covariance_enu_m2=cov, covariance_type=cov_type,
                       invalid=invalid)]

    def _on_rmc(self, msg, talker: str) -> list:
        events: list = []
        if msg.datestamp is not None:
            events += self._set_date(msg.datestamp, msg.timestamp, 'RMC')
        valid = msg.status == 'A'
        speed = _float(msg.spd_over_grnd) * KNOT_MPS
        if valid and not self._vtg_seen and math.isfinite(speed):
            events += self._velocity('RMC', msg.timestamp, speed, _float(msg.true_course))
        self._rmc_since_gga += 1
        if self._rmc_since_gga >= 2:
            lat, lon = _lat_lon(msg) if valid else (NAN, NAN)
            status = STATUS_FIX if valid and math.isfinite(lat) and math.isfinite(lon) else STATUS_NO_FIX
            invalid = self._invalid(fix_problem(lat, lon)) if status == STATUS_FIX else ''
            if invalid:
                status = STATUS_NO_FIX
            if status == STATUS_NO_FIX:
                lat = lon = NAN
            events.append(GpsFix(sentence='RMC', talker=talker, utc_time=msg.timestamp,
                                 utc=self._full_utc(msg.timestamp), latitude_deg=lat, longitude_deg=lon,
                                 altitude_m=NAN, altitude_msl_m=NAN, geoid_separation_m=NAN, quality=-1,
                                 status=status, service=TALKER_SERVICE.get(talker, SERVICE_GPS),
                                 hdop=NAN, satellites=0, covariance_enu_m2=(NAN, NAN, NAN),
                                 covariance_type=COV_UNKNOWN, invalid=invalid))
        return events

    def _on_vtg(self, msg, talker: str) -> list:
        self._vtg_seen = True
        speed_kmph = _float(msg.spd_over_grnd_kmph)
        speed = speed_kmph / 3.6 if math.isfinite(speed_kmph) else _float(msg.spd_over_grnd_kts) * KNOT_MPS
        if not math.isfinite(speed):
            return []
        return self._velocity('VTG', None, speed, _float(msg.true_track))

    def _velocity(self, sentence: str, tod: dt.time | None, speed_mps: float, course_deg: float) -> list:
        """A velocity event, unless its speed is impossible; an impossible course becomes unknown."""
        if not 0.0 <= speed_mps <= MAX_SPEED_MPS:
            self._invalid('speed')
            return []
        if not (math.isnan(course_deg) or 0.0 <= course_deg <= 360.0):
            self._invalid('course')
            course_deg = NAN
        return [GpsVelocity(sentence, tod, speed_mps, course_deg)]

    def _invalid(self, reason: str) -> str:
        if reason:
            self.stats.invalid[reason] += 1
        return reason

    def _on_gst(self, msg, talker: str) -> list:
        std_lat, std_lon, std_alt = (_float(msg.std_dev_latitude), _float(msg.std_dev_longitude),
                                     _float(msg.std_dev_altitude))
        if all(math.isfinite(v) for v in (std_lat, std_lon, std_alt)):
            if min(std_lat, std_lon, std_alt) < 0.0:
                self._invalid('gst')
                return []
            self._gst = (msg.timestamp, (std_lon ** 2, std_lat ** 2, std_alt ** 2))
        return []

    def _on_zda(self, msg, talker: str) -> list:
        if msg.year in (None, '') or msg.month in (None, '') or msg.day in (None, ''):
            return []
        return self._set_date(dt.date(int(msg.year), int(msg.month), int(msg.day)), msg.timestamp, 'ZDA')

    def _on_gsa(self, msg, talker: str) -> list:
        return []          # parsed for validation and counting; DOPs are taken from GGA


def _seconds(tod: dt.time) -> float:
    return tod.hour * 3600 + tod.minute * 60 + tod.second + tod.microsecond * 1e-6


# -- formatting (simulation bridge, tests) ------------------------------------------------------
def with_checksum(body: str) -> str:
    """`$body*hh` for a sentence body without `$`/`*`."""
    return f'${body}*{checksum(body):02X}'


def _ddmm(value_deg: float, deg_digits: int, hemis: str) -> tuple[str, str]:
    hemi = hemis[0] if value_deg >= 0 else hemis[1]
    v = abs(value_deg)
    deg = int(v)
    minutes = (v - deg) * 60.0
    if round(minutes, 6) >= 60.0:
        deg, minutes = deg + 1, 0.0
    return f'{deg:0{deg_digits}d}{minutes:09.6f}', hemi


def format_sentences(utc: dt.datetime, latitude_deg: float, longitude_deg: float, altitude_m: float,
                     speed_mps: float, course_deg: float, *, geoid_separation_m: float = 0.0,
                     quality: int = 1, satellites: int = 10, hdop: float = 0.9,
                     std_enu_m: tuple[float, float, float] = (1.5, 1.5, 3.0),
                     talker: str = 'GP') -> list[str]:
    """RMC, VTG, GST and GGA sentences (with checksums, no line ending) for one epoch, in an
    order that lets `NmeaDecoder` give the GGA fix this epoch's date and GST covariance.

    `altitude_m` is ellipsoidal, as in NavSatFix; GGA gets altitude - geoid separation.
    Positions carry 6 decimals of minutes (~2 mm)."""
    t = utc.astimezone(dt.UTC)
    hms = f'{t.hour:02d}{t.minute:02d}{t.second:02d}.{t.microsecond // 10000:02d}'
    lat, ns = _ddmm(latitude_deg, 2, 'NS')
    lon, ew = _ddmm(longitude_deg, 3, 'EW')
    knots, kmph = speed_mps / KNOT_MPS, speed_mps * 3.6
    course = course_deg % 360.0
    status = 'A' if quality > 0 else 'V'
    std_e, std_n, std_u = std_enu_m
    return [with_checksum(b) for b in (
        f'{talker}RMC,{hms},{status},{lat},{ns},{lon},{ew},{knots:.4f},{course:.2f},'
        f'{t.day:02d}{t.month:02d}{t.year % 100:02d},,,A',
        f'{talker}VTG,{course:.2f},T,,M,{knots:.4f},N,{kmph:.4f},K,A',
        f'{talker}GST,{hms},{math.hypot(std_e, std_n):.2f},,,,{std_n:.3f},{std_e:.3f},{std_u:.3f}',
        f'{talker}GGA,{hms},{lat},{ns},{lon},{ew},{quality},{satellites:02d},{hdop:.1f},'
        f'{altitude_m - geoid_separation_m:.3f},M,{geoid_separation_m:.3f},M,,',
    )]
