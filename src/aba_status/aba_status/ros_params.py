"""A string-list parameter whose default is the empty list (rclpy cannot infer a type from `[]`)."""
from __future__ import annotations

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.parameter import Parameter


def declare_string_list(node, name: str, description: str) -> list[str]:
    value = node.declare_parameter(name, Parameter.Type.STRING_ARRAY,
                                   ParameterDescriptor(description=description)).value   # None when not set
    return [str(v) for v in (value or [])]
