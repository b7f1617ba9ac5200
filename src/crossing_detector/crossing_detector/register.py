"""Crossing register: where the crossings are, in the form asset owners keep them (CSV or GeoJSON).

One row per crossing: id, crossing type (e.g. ``54E1-1:9``, thesis 4.2), WGS84 latitude/longitude
of the nose tip, ``heading_deg`` = heading of the through route from the closure rail towards the
nose tip (degrees clockwise from north; a train running this way passes in the *facing* direction,
thesis 4.3.2), ``nose_side`` = the rail (``left``/``right``) the nose is on, seen looking along
``heading_deg``, and an optional track name.

CSV header: ``id,type,lat,lon,heading_deg,nose_side,track`` (``track`` may be absent or empty).
GeoJSON: a FeatureCollection of Point features, coordinates ``[lon, lat]``, properties ``id``,
``type``, ``heading_deg``, ``nose_side``, ``track``.

Invalid rows are reported with their line (CSV) or feature (GeoJSON, 0-based) number and skipped;
a register without any valid row is a ``ValueError``. Crossing types the detector has no
calibration for are accepted here (the detector answers "not calibrated").
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping

NOSE_SIDES = ('left', 'right')
CSV_COLUMNS = ('id', 'type', 'lat', 'lon', 'heading_deg', 'nose_side', 'track')


@dataclass(frozen=True)
class Crossing:
    """One crossing of the register (nose tip position and through-route heading)."""

    id: str
    type: str
    lat_deg: float
    lon_deg: float
    heading_deg: float        # through route, closure rail -> nose tip, clockwise from north
    nose_side: str            # 'left' | 'right', seen looking along heading_deg
    track: str = ''

    def __post_init__(self) -> None:
        if not self.id.strip():
            raise ValueError('id is empty')
        if not self.type.strip():
            raise ValueError('type is empty')
        if not (math.isfinite(self.lat_deg) and -90.0 <= self.lat_deg <= 90.0):
            raise ValueError(f'lat {self.lat_deg!r} is not a latitude in [-90, 90]')
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f'lon {self.lon_deg!r} is not a longitude in [-180, 180]')
        if not math.isfinite(self.heading_deg):
            raise ValueError(f'heading_deg {self.heading_deg!r} is not finite')
        if self.nose_side not in NOSE_SIDES:
            raise ValueError(f'nose_side must be one of {NOSE_SIDES}, got {self.nose_side!r}')
        object.__setattr__(self, 'heading_deg', self.heading_deg % 360.0)


@dataclass
class Register:
    """The valid crossings of a register file and what was wrong with the others."""

    crossings: tuple[Crossing, ...]
    warnings: list[str] = field(default_factory=list)
    source: str = ''

    def __len__(self) -> int:
        return len(self.crossings)

    def by_id(self, crossing_id: str) -> Crossing:
        for c in self.crossings:
            if c.id == crossing_id:
                return c
        raise KeyError(crossing_id)


def _crossing_from_fields(values: Mapping[str, object]) -> Crossing:
    """Build a Crossing from raw field values (strings from CSV, JSON values from GeoJSON)."""
    def number(key: str) -> float:
        raw = values.get(key)
        if raw is None or (isinstance(raw, str) and not raw.strip()):
            raise ValueError(f'{key} is missing')
        if isinstance(raw, bool):
            raise ValueError(f'{key} {raw!r} is not a number')
        try:
            return float(raw)   # type: ignore[arg-type]  # any YAML/CSV value: a non-number raises, caught here
        except (TypeError, ValueError):
            raise ValueError(f'{key} {raw!r} is not a number') from None

    def text(key: str, required: bool = True) -> str:
        raw = values.get(key)
        if raw is None:
            if required:
                raise ValueError(f'{key} is missing')
            return ''
        return str(raw).strip()

    return Crossing(id=text('id'), type=text('type'), lat_deg=number('lat'), lon_deg=number('lon'),
                    heading_deg=number('heading_deg'), nose_side=text('nose_side').lower(),
                    track=text('track', required=False))


def _finish(rows: Iterable[tuple[str, Mapping[str, object]]], warnings: list[str], source: str) -> Register:
    crossings: list[Crossing] = []
    seen: dict[str, str] = {}
    for where, values in rows:
        try:
            c = _crossing_from_fields(values)
        except ValueError as exc:
            warnings.append(f'{source}: {where}: {exc}; skipped')
            continue
        if c.id in seen:
            warnings.append(f'{source}: {where}: id {c.id!r} already defined at {seen[c.id]}; skipped')
            continue
        seen[c.id] = where
        crossings.append(c)
    if not crossings:
        detail = '; '.join(warnings[-3:]) if warnings else 'no rows'
        raise ValueError(f'crossing register {source} has no valid crossing ({detail})')
    return Register(crossings=tuple(crossings), warnings=warnings, source=source)


def _load_csv(text: str, source: str) -> Register:
    lines = text.splitlines()
    reader = csv.DictReader(lines)
    if reader.fieldnames is None:
        raise ValueError(f'crossing register {source} is empty')
    header = [h.strip().lower() for h in reader.fieldnames]
    missing = [c for c in CSV_COLUMNS[:-1] if c not in header]
    if missing:
        raise ValueError(f'crossing register {source}: CSV header lacks {missing} '
                         f'(expected {",".join(CSV_COLUMNS)})')
    reader.fieldnames = header
    warnings: list[str] = []

    def rows():
        for record in reader:
            line = reader.line_num
            if not any((v or '').strip() for v in record.values() if isinstance(v, str)):
                continue                           # blank line
            if None in record:
                warnings.append(f'{source}: line {line}: more fields than the header; extra ignored')
            yield f'line {line}', {k: v for k, v in record.items() if k is not None}
    return _finish(rows(), warnings, source)


def _load_geojson(text: str, source: str) -> Register:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f'crossing register {source} is not valid JSON: {exc}') from None
    if not isinstance(doc, dict) or doc.get('type') != 'FeatureCollection' \
            or not isinstance(doc.get('features'), list):
        raise ValueError(f'crossing register {source} is not a GeoJSON FeatureCollection')
    warnings: list[str] = []

    def rows():
        for i, feature in enumerate(doc['features']):
            where = f'feature {i}'
            geometry = feature.get('geometry') if isinstance(feature, dict) else None
            if not isinstance(geometry, dict) or geometry.get('type') != 'Point':
                warnings.append(f'{source}: {where}: geometry is not a Point; skipped')
                continue
            coords = geometry.get('coordinates')
            if not isinstance(coords, list) or len(coords) < 2:
                warnings.append(f'{source}: {where}: Point coordinates must be [lon, lat]; skipped')
                continue
            props = feature.get('properties') or {}
            if not isinstance(props, dict):
                warnings.append(f'{source}: {where}: properties is not an object; skipped')
                continue
            yield where, {**props, 'lon': coords[0], 'lat': coords[1]}
    return _finish(rows(), warnings, source)


def load_register(path: str | Path) -> Register:
    """Load a CSV or GeoJSON register (by extension ``.csv`` / ``.geojson``/``.json``, else by content)."""
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8-sig')
    except OSError as exc:
        raise ValueError(f'cannot read crossing register {path}: {exc}') from None
    suffix = path.suffix.lower()
    if suffix in ('.geojson', '.json') or (suffix != '.csv' and text.lstrip().startswith('{')):
        return _load_geojson(text, str(path))
    return _load_csv(text, str(path))


def write_csv(crossings: Iterable[Crossing], path: str | Path) -> None:
    """Write crossings as a register CSV that `load_register` reads back unchanged."""
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for c in crossings:
            w.writerow([c.id, c.type, repr(float(c.lat_deg)), repr(float(c.lon_deg)),
                        repr(float(c.heading_deg)), c.nose_side, c.track])
