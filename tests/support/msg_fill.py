"""Fill every field of a ROS message with distinct, deterministic values and compare two
messages field by field, using the rosidl introspection of the generated classes."""
from __future__ import annotations

import array
import re

import numpy as np
from aba_msgs.msg import AbaBlock, AbaChannel, CrossingAssessment, CrossingHealth, CrossingPassage, Tacho

MESSAGE_TYPES = (AbaChannel, AbaBlock, Tacho, CrossingPassage, CrossingAssessment, CrossingHealth)
LONG_ARRAY = 25_600          # one second of one channel at 25.6 kHz

_INT_RANGES = {'int8': (-128, 127), 'uint8': (0, 255), 'int16': (-2**15, 2**15 - 1),
               'uint16': (0, 2**16 - 1), 'int32': (-2**31, 2**31 - 1), 'uint32': (0, 2**32 - 1),
               'int64': (-2**63, 2**63 - 1), 'uint64': (0, 2**64 - 1)}


def _scalar(kind: str, seed: int):
    if kind in ('float', 'double', 'float32', 'float64'):
        return float(seed) * 1.25 + 0.5
    if kind == 'boolean':
        return seed % 2 == 1
    if kind == 'string':
        return f'value-{seed}-ü'
    if kind == 'octet':
        return bytes([seed % 256])
    lo, hi = _INT_RANGES[kind]
    offset = 1 + seed % min(hi - lo, 1000)    # near the extremes of the type, never 0
    return hi - offset if seed % 2 else lo + offset if lo < 0 else offset


def _value(type_str: str, seed: int):
    m = re.fullmatch(r'sequence<([^,>]+)(?:, \d+)?>', type_str)
    fixed = re.fullmatch(r'(\w+(?:/\w+)*)\[(\d+)\]', type_str)
    if m:
        inner = m.group(1)
        if inner == 'float':
            return array.array('f', (np.arange(LONG_ARRAY, dtype=np.float32) * 0.001 + seed).tobytes())
        if inner in _INT_RANGES or inner in ('double', 'boolean', 'string'):
            return [_scalar(inner, seed + i) for i in range(3)]   # booleans alternate: T, F, T or F, T, F
        return [fill(_msg_class(inner), seed + i) for i in range(2)]
    if fixed:
        inner, n = fixed.group(1), int(fixed.group(2))
        return np.array([_scalar(inner, seed + i) for i in range(n)])
    if '/' in type_str:
        return fill(_msg_class(type_str), seed)
    if type_str == 'boolean':
        return True          # never the default
    return _scalar(type_str, seed)


def _msg_class(type_str: str):
    pkg, name = type_str.split('/')[0], type_str.split('/')[-1]
    module = __import__(f'{pkg}.msg', fromlist=[name])
    return getattr(module, name)


def fill(cls, seed: int = 1):
    msg = cls()
    for i, (field, type_str) in enumerate(msg.get_fields_and_field_types().items()):
        setattr(msg, field, _value(type_str, seed * 31 + i))
    return msg


def differences(a, b, path: str = '') -> list[str]:
    """Human-readable list of every field where `a` and `b` differ (empty when equal)."""
    if hasattr(a, 'get_fields_and_field_types'):
        out = []
        for field in a.get_fields_and_field_types():
            out += differences(getattr(a, field), getattr(b, field), f'{path}.{field}')
        return out
    if isinstance(a, (list, tuple)) and a and hasattr(a[0], 'get_fields_and_field_types'):
        if len(a) != len(b):
            return [f'{path}: length {len(a)} != {len(b)}']
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f'{path}[{i}]')]
    if isinstance(a, (array.array, np.ndarray, list, tuple)):
        x, y = np.asarray(a), np.asarray(b)
        return [] if x.shape == y.shape and np.array_equal(x, y) else [f'{path}: arrays differ']
    return [] if a == b else [f'{path}: {a!r} != {b!r}']
