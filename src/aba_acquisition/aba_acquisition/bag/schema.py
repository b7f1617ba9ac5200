"""Messages of a bag decoded with the definition stored in the bag, not only the installed one.

Every MCAP channel of a ROS 2 bag names a ``ros2msg`` schema: the full message definition the
recorder used. When it differs from the installed definition (a bag recorded before a message
gained fields, e.g. `CrossingPassage.impact_where_expected`), decoding its CDR bytes with the
installed type misreads every field after the first difference. `SchemaUpgrade` compares the
two definitions field by field (the stored text parsed by rosbags), and when they differ decodes
each message with the stored one and re-serializes it in the installed layout:

* fields in both: copied (numbers cast to the installed type, nested messages upgraded alike);
* fields the bag lacks: a float is NaN (not recorded), an integer 0, a bool False, a string
  empty, a sequence empty, a fixed array filled alike, a nested message built from these;
* fields only the bag has: dropped.

A stored schema that cannot be parsed, or a field whose type changed in a way no cast carries
(a string became a number, a message became an array), is a `BagSchemaError` for that topic.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from rosbags.interfaces import Nodetype

from .types import normalize_msgtype, typestore

_FLOATS = frozenset({'float32', 'float64'})
_NUMBERS = _FLOATS | frozenset({'bool', 'byte', 'char', 'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32',
                                'int64', 'uint64'})
_NUMPY = {'float32': np.float32, 'float64': np.float64, 'int8': np.int8, 'uint8': np.uint8, 'byte': np.uint8,
          'char': np.uint8, 'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32, 'uint32': np.uint32,
          'int64': np.int64, 'uint64': np.uint64, 'bool': np.bool_}
BASE, NAME, ARRAY, SEQUENCE = Nodetype.BASE, Nodetype.NAME, Nodetype.ARRAY, Nodetype.SEQUENCE


class BagSchemaError(ValueError):
    """The messages of one topic cannot be decoded from the definition stored in the bag."""


@dataclass(frozen=True)
class TopicSchemaError:
    """A topic whose messages were skipped: its stored schema is unusable (the rest was read)."""
    path: str
    topic: str
    msgtype: str
    reason: str
    messages: int = 0

    def describe(self) -> str:
        return f'{self.path}: topic {self.topic} ({self.msgtype}): {self.reason}; its messages are skipped'


def _stored_store(msgtype: str, encoding: str, definition: str):
    from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
    parse = {'ros2msg': lambda: get_types_from_msg(definition, msgtype),
             'ros2idl': lambda: get_types_from_idl(definition)}
    if encoding not in parse:
        raise BagSchemaError(f'schema encoding {encoding!r} is not supported (ros2msg, ros2idl)')
    store = get_typestore(Stores.EMPTY)
    try:
        store.register(parse[encoding]())
    except Exception as exc:        # rosbags raises its own parser errors
        raise BagSchemaError(f'the stored definition cannot be parsed ({type(exc).__name__}: '
                             f'{str(exc).splitlines()[0] if str(exc) else "no detail"})') from None
    if msgtype not in store.fielddefs:
        raise BagSchemaError('the stored definition does not define the type')
    missing = sorted(_undefined(store, msgtype))
    if missing:
        raise BagSchemaError(f'the stored definition cannot be parsed (it uses undefined type(s) {", ".join(missing)})')
    return store


def _undefined(store, msgtype: str, seen: set | None = None) -> set[str]:
    """Types `msgtype` refers to that the store does not define (a garbled definition)."""
    seen = set() if seen is None else seen
    if msgtype in seen:
        return set()
    seen.add(msgtype)
    if msgtype not in store.fielddefs:
        return {msgtype}
    out: set[str] = set()
    for _, desc in store.fielddefs[msgtype][1]:
        while desc[0] in (ARRAY, SEQUENCE):
            desc = desc[1][0]
        if desc[0] == NAME:
            out |= _undefined(store, desc[1], seen)
    return out


class SchemaUpgrade:
    """Stored definition -> installed layout for one message type (see the module docstring).

    `needed` is False when the two definitions have the same fields (every bag the suite writes
    now): the CDR bytes are then used as they are.
    """

    def __init__(self, msgtype: str, encoding: str, definition: str) -> None:
        self.msgtype = normalize_msgtype(msgtype)
        self.new = typestore()
        if self.msgtype not in self.new.fielddefs:
            raise KeyError(self.msgtype)
        self.old = _stored_store(self.msgtype, encoding, definition)
        self.differences: list[str] = []
        self._convert = self._message(self.msgtype, self.msgtype, self.msgtype)
        self.needed = bool(self.differences)

    def __call__(self, cdr: bytes) -> bytes:
        if not self.needed:
            return cdr
        msg = self.old.deserialize_cdr(cdr, self.msgtype)
        return bytes(self.new.serialize_cdr(self._convert(msg), self.msgtype))

    # -- building the converter (raises BagSchemaError for an impossible change) ----------------
    def _message(self, old_name: str, new_name: str, where: str) -> Callable[[Any], Any]:
        old_fields = dict(self.old.fielddefs[old_name][1])
        new_fields = self.new.fielddefs[new_name][1]
        cls = self.new.types[new_name]
        plan: list[tuple[str, Callable[[Any], Any] | None, Any]] = []
        for name, desc in new_fields:
            if name in old_fields:
                plan.append((name, self._field(old_fields[name], desc, f'{where}.{name}'), None))
            else:
                self.differences.append(f'{where}.{name} not in the bag')
                plan.append((name, None, self._default(desc)))
        self.differences += [f'{where}.{n} dropped' for n in old_fields if n not in dict(new_fields)]
        if [n for n in old_fields if n in dict(new_fields)] != [n for n, _ in new_fields if n in old_fields]:
            self.differences.append(f'{where}: field order changed')

        def convert(msg):
            return cls(**{n: (conv(getattr(msg, n)) if conv else make()) for n, conv, make in plan})
        return convert

    def _field(self, old: tuple, new: tuple, where: str) -> Callable[[Any], Any]:
        (ok, os_), (nk, ns) = old, new
        if ok != nk:
            raise BagSchemaError(f'field {where} changed kind in a way no conversion carries')
        if nk == BASE:
            (ot, obound), (nt, nbound) = os_, ns
            if ot != nt or obound != nbound:
                self.differences.append(f'{where}: {ot} -> {nt}')
            if ot == nt:
                return _same
            if ot in _NUMBERS and nt in _NUMBERS:
                return _NUMPY[nt].__call__ if nt != 'bool' else bool
            if ot == nt == 'string' or {ot, nt} <= {'string', 'wstring'}:
                return _same
            raise BagSchemaError(f'field {where} changed type from {ot} to {nt}')
        if nk == NAME:
            return self._message(os_, ns, where)
        (osub, olen), (nsub, nlen) = os_, ns
        if nk == ARRAY and olen != nlen:
            raise BagSchemaError(f'field {where} changed its fixed length from {olen} to {nlen}')
        element = self._field(osub, nsub, f'{where}[]')
        if nsub[0] == BASE and nsub[1][0] in _NUMPY:
            dtype = _NUMPY[nsub[1][0]]
            return lambda v: np.asarray(v).astype(dtype)
        if element is _same:
            return _same
        return lambda v: [element(x) for x in v]

    def _default(self, desc: tuple) -> Callable[[], Any]:
        kind, spec = desc
        if kind == BASE:
            t = spec[0]
            value: Any = (math_nan if t in _FLOATS else False if t == 'bool' else '' if 'string' in t else 0)
            return lambda: value
        if kind == NAME:
            cls = self.new.types[spec]
            fields = [(n, self._default(d)) for n, d in self.new.fielddefs[spec][1]]
            return lambda: cls(**{n: make() for n, make in fields})
        sub, length = spec
        if kind == SEQUENCE:
            if sub[0] == BASE and sub[1][0] in _NUMPY:
                dtype = _NUMPY[sub[1][0]]
                return lambda: np.zeros(0, dtype)
            return list
        element = self._default(sub)
        if sub[0] == BASE and sub[1][0] in _NUMPY:
            dtype = _NUMPY[sub[1][0]]
            return lambda: np.full(length, element(), dtype)
        return lambda: [element() for _ in range(length)]


math_nan = float('nan')


@functools.lru_cache(maxsize=64)
def schema_upgrade(msgtype: str, encoding: str, definition: str) -> SchemaUpgrade | BagSchemaError | None:
    """The upgrade of a stored schema (cached: split files repeat it); None for a type that is not
    installed (its bytes are passed on as they are), the error for an unusable schema."""
    try:
        return SchemaUpgrade(msgtype, encoding, definition)
    except BagSchemaError as exc:
        return exc
    except (KeyError, ValueError):      # not installed, or not a ROS 2 type name
        return None


def _same(v):
    return v
