"""Declaring parameters with full descriptors (type, range, read-only) in one call each."""
from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType

_TYPES = {
    bool: ParameterType.PARAMETER_BOOL,
    int: ParameterType.PARAMETER_INTEGER,
    float: ParameterType.PARAMETER_DOUBLE,
    str: ParameterType.PARAMETER_STRING,
}


def declare(node, name: str, default, description: str, *, low=None, high=None,
            read_only: bool = False, choices: tuple[str, ...] | None = None):
    """Declare one parameter; returns its value. Out-of-range values are refused by rclpy
    with a reason naming the range (at start-up and on later set_parameters calls)."""
    kind = type(default)
    desc = ParameterDescriptor(description=description, type=_TYPES[kind], read_only=read_only)
    if choices:
        desc.additional_constraints = "one of: " + ", ".join(choices)
    if low is not None or high is not None:
        if kind is int:
            desc.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
        elif kind is float:
            desc.floating_point_range = [
                FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
        else:
            raise TypeError(f"range given for non-numeric parameter {name}")
    value = node.declare_parameter(name, default, desc).value
    if choices and value not in choices:
        raise ValueError(f"parameter {name}={value!r} is not one of {choices}")
    if choices:
        node.add_on_set_parameters_callback(_choice_guard(name, choices))
    return value


def _choice_guard(name: str, choices: tuple[str, ...]):
    from rcl_interfaces.msg import SetParametersResult

    def guard(params):
        for p in params:
            if p.name == name and p.value not in choices:
                return SetParametersResult(
                    successful=False, reason=f"{name} must be one of {', '.join(choices)}")
        return SetParametersResult(successful=True)
    return guard
