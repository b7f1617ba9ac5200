"""Declared, typed, validated ROS parameters (loadable from `--params-file`).

Each node lists its parameters once as `Param` specs; `declare_all` declares them with a
descriptor and returns their values, raising `ValueError` naming the parameter when a value
breaks its check, so a nonsense YAML stops the node at start-up with a clear message.
"""
from __future__ import annotations

import inspect
import io
import tokenize
from dataclasses import dataclass
from typing import Any, Callable, Iterable

from rcl_interfaces.msg import ParameterDescriptor


@dataclass(frozen=True)
class Param:
    name: str
    default: Any               # its Python type fixes the ROS parameter type; use 0.0 for doubles
    description: str
    check: Callable[[Any], bool] | None = None
    check_text: str = ''       # what `check` demands, for the error message


def positive(v: Any) -> bool:
    return v > 0


def non_negative(v: Any) -> bool:
    return v >= 0


def one_of(*choices: str) -> Callable[[Any], bool]:
    return lambda v: v in choices


def declare_all(node, specs: Iterable[Param]) -> dict[str, Any]:
    """Declare every spec on `node` and return {name: value}; ValueError on a failed check."""
    values: dict[str, Any] = {}
    for spec in specs:
        node.declare_parameter(spec.name, spec.default,
                               ParameterDescriptor(description=spec.description))
        value = node.get_parameter(spec.name).value
        if spec.check is not None and not spec.check(value):
            raise ValueError(f'parameter {spec.name!r} = {value!r} is invalid: {spec.check_text or "check failed"}')
        values[spec.name] = value
    return values


def field_comments(cls: type) -> dict[str, str]:
    """{field: its trailing `# comment`} of a dataclass's source, so a config dataclass documents
    its fields once, in its own source, and the ROS parameter descriptions (and the generated
    parameter tables in docs/) repeat that text."""
    out: dict[str, str] = {}
    pending: str | None = None
    for tok in tokenize.generate_tokens(io.StringIO(inspect.getsource(cls)).readline):
        if tok.type == tokenize.NAME and pending is None and tok.start[1] == 4:
            pending = tok.string               # a name at class-body indentation: maybe a field
        elif tok.type == tokenize.COMMENT and pending is not None:
            out[pending] = tok.string.lstrip('#').strip()
        elif tok.type in (tokenize.NEWLINE, tokenize.NL):
            pending = None
    return out


def load_node_params(path: str, node_name: str) -> dict[str, Any]:
    """The parameters a ROS 2 `--params-file` YAML gives node `node_name`, flattened as ROS
    flattens them (`fusion: {a: 1}` -> `fusion.a`), with `/**` entries applied first.

    Lets the offline tools read the very file the nodes run with, without rclpy.
    """
    import yaml

    with open(path) as f:
        doc = yaml.safe_load(f) or {}
    if not isinstance(doc, dict):
        raise ValueError(f'{path}: not a ROS 2 parameter file (top level is not a mapping)')

    def flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                flatten(f'{prefix}{k}.', v, out)
        else:
            out[prefix[:-1]] = value

    params: dict[str, Any] = {}
    for key in ('/**', node_name, '/' + node_name):
        section = doc.get(key)
        if isinstance(section, dict):
            flatten('', section.get('ros__parameters', {}), params)
    return params
