"""A node's ROS parameters as a table (one source of truth): the node declares from it,
`--help`, docs/parameters.md and the launcher's checks read it, without starting a node."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType

_TYPES = {
    bool: (ParameterType.PARAMETER_BOOL, "bool"),
    int: (ParameterType.PARAMETER_INTEGER, "int"),
    float: (ParameterType.PARAMETER_DOUBLE, "double"),
    str: (ParameterType.PARAMETER_STRING, "string"),
}


@dataclass(frozen=True)
class Param:
    """One ROS parameter: its type is its default's; `low`..`high` inclusive (numbers);
    `choices` (strings); `read_only`: fixed once the node has started."""

    name: str
    default: object
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    choices: Optional[tuple] = None
    read_only: bool = False

    def __post_init__(self):
        if type(self.default) not in _TYPES:
            raise TypeError(f"parameter {self.name}: unsupported type {type(self.default).__name__}")
        if (self.low is not None or self.high is not None) and type(self.default) not in (int, float):
            raise TypeError(f"range given for non-numeric parameter {self.name}")

    @property
    def kind(self) -> type:
        return type(self.default)

    @property
    def type_name(self) -> str:
        return _TYPES[self.kind][1]

    def range_text(self) -> str:
        if self.choices:
            return "one of: " + ", ".join(self.choices)
        if self.low is not None or self.high is not None:
            return f"[{show_value(self.low)}, {show_value(self.high)}]"
        return ""

    def descriptor(self) -> ParameterDescriptor:
        desc = ParameterDescriptor(description=self.description, type=_TYPES[self.kind][0],
                                   read_only=self.read_only)
        if self.choices:
            desc.additional_constraints = self.range_text()
        if self.kind is int and self.low is not None:
            desc.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)]
        elif self.kind is float and self.low is not None:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(self.low), to_value=float(self.high), step=0.0)]
        return desc

    def coerce(self, value):
        """`value` as this parameter's type where that loses nothing (an int for a double)."""
        if self.kind is float and type(value) is int:
            return float(value)
        return value

    def problem(self, value, strict: bool = False) -> Optional[str]:
        """Why `value` would be refused (what rclpy refuses at start-up), or None.
        `strict`: an int for a double is refused too (as rclpy does in a params file)."""
        value = value if strict else self.coerce(value)
        if type(value) is not self.kind:
            hint = f" (write {float(value)!r})" if self.kind is float and type(value) is int else ""
            got = _TYPES.get(type(value), (0, type(value).__name__))[1]
            return f"{self.name}={show_value(value)}: must be {_a(self.type_name)}, got {_a(got)}{hint}"
        if self.choices and value not in self.choices:
            return f"{self.name}={show_value(value)}: must be {self.range_text()}"
        if self.low is not None and not self.low <= value <= self.high:
            return f"{self.name}={show_value(value)}: must be in {self.range_text()}"
        return None


@dataclass(frozen=True)
class NodeParams:
    """The parameters of one node executable (`ros2 run <package> <executable>`);
    `retired`: (name, why) of parameters it no longer has, so a launch naming one is told why."""

    package: str
    executable: str
    summary: str
    params: tuple
    retired: tuple = ()

    def __iter__(self):
        return iter(self.params)

    def get(self, name: str) -> Optional[Param]:
        return next((p for p in self.params if p.name == name), None)

    def names(self) -> list[str]:
        return [p.name for p in self.params]

    def retired_why(self, name: str) -> Optional[str]:
        return dict(self.retired).get(name)

    def help_text(self) -> str:
        """What `<executable> --help` prints: usage, then the parameter table."""
        rows = [(p.name, p.type_name, show_value(p.default), p.range_text() or "-",
                 ("read-only; " if p.read_only else "") + p.description) for p in self.params]
        heads = ("name", "type", "default", "range", "what it does")
        widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(heads[:4])]
        lines = [f"usage: {self.executable} [-h] [--debug] [--ros-args -p NAME:=VALUE ... "
                 f"-r __node:=NAME --params-file FILE]", "", self.summary, "",
                 "ROS parameters (set with --ros-args -p NAME:=VALUE; read-only ones only at "
                 "start-up):"]
        for row in (heads, *rows):
            lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(row, widths)) + "  " + row[4])
        lines += ["", "--debug: a Python traceback instead of a one-line error."]
        return "\n".join(lines)

    def markdown(self) -> str:
        lines = [f"## `{self.executable}` ({self.package})", "", self.summary, "",
                 "| name | type | default | range | read-only | what it does |",
                 "|---|---|---|---|---|---|"]
        for p in self.params:
            lines.append(f"| `{p.name}` | {p.type_name} | `{show_value(p.default)}` | "
                         f"{p.range_text() or '-'} | {'yes' if p.read_only else 'no'} | "
                         f"{p.description} |")
        if self.retired:
            lines += ["", "Removed (a launch naming one is refused, saying why): "
                      + ", ".join(f"`{name}`" for name, _ in self.retired) + "."]
        return "\n".join(lines)


def _a(word: str) -> str:
    return ("an " if word[0] in "aeiou" else "a ") + word


def show_value(value) -> str:
    """A value as a user writes it (`-p NAME:=VALUE`, YAML)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value if value else "''"
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return f"{value:.1f}"
    return f"{value:g}" if isinstance(value, float) else str(value)


def declare_all(node, table: NodeParams) -> dict:
    """Declare every parameter of `table` on `node`; returns {name: value}. Out-of-range
    values are refused by rclpy with a reason naming the range (at start-up and on later
    set_parameters calls); a string outside its choices likewise, by a guard."""
    values = {}
    for param in table:
        value = node.declare_parameter(param.name, param.default, param.descriptor()).value
        if param.choices and value not in param.choices:
            raise ValueError(f"parameter {param.problem(value)}")
        values[param.name] = value
    guarded = {p.name: p for p in table if p.choices}
    if guarded:
        node.add_on_set_parameters_callback(_choice_guard(guarded))
    return values


def _choice_guard(guarded: dict):
    from rcl_interfaces.msg import SetParametersResult

    def guard(params):
        for p in params:
            if p.name in guarded and p.value not in guarded[p.name].choices:
                return SetParametersResult(successful=False, reason=guarded[p.name].problem(p.value))
        return SetParametersResult(successful=True)
    return guard
