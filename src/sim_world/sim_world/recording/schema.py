"""`ros2msg` schema text of a message type, the way rosbag2 stores it in MCAP (no rclpy).

The top-level .msg definition comes first; every dependency follows once, each after a line
of 80 '=' and a line `MSG: pkg/msg/Type`. Definitions are read from the `share/<pkg>/msg`
folders of the ament prefixes (AMENT_PREFIX_PATH, then this interpreter's prefix).
"""
from __future__ import annotations

import os
import sys
from functools import lru_cache
from pathlib import Path
from typing import Iterable, List, Optional, Sequence, Tuple

SEPARATOR = "=" * 80
PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
    # legacy ROS 1 aliases still accepted by rosidl
    "time", "duration",
})


def normalize_type_name(type_name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'; ValueError otherwise."""
    parts = type_name.strip().split("/")
    if len(parts) == 2 and all(parts):
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and all(parts) and parts[1] == "msg":
        return type_name.strip()
    raise ValueError(f"type_name must be 'pkg/msg/Type' or 'pkg/Type', got {type_name!r}")


def ament_prefixes() -> List[Path]:
    """Install prefixes to search: AMENT_PREFIX_PATH in order, then sys.prefix."""
    prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(Path(sys.prefix))
    seen, out = set(), []
    for p in prefixes:
        if p not in seen:
            seen.add(p)
            out.append(p)
    return out


def find_msg_file(type_name: str, prefixes: Optional[Sequence[Path]] = None) -> Path:
    """The .msg file of `type_name`; FileNotFoundError naming the folders searched."""
    pkg, _, name = normalize_type_name(type_name).split("/")
    searched = []
    for prefix in (prefixes if prefixes is not None else ament_prefixes()):
        candidate = Path(prefix) / "share" / pkg / "msg" / f"{name}.msg"
        if candidate.is_file():
            return candidate
        searched.append(str(candidate.parent))
    raise FileNotFoundError(f"no definition of {type_name} in: {', '.join(searched) or '(none)'}")


def field_dependencies(definition: str, package: str) -> List[str]:
    """Non-primitive field types of a .msg text, as 'pkg/msg/Type', in order of first use."""
    deps: List[str] = []
    for raw in definition.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        token = line.split()[0]
        if "=" in token:  # 'uint8 X=1' has no space before '=' in some files; type is still first
            token = token.split("=")[0]
        base = token.split("[")[0]
        base = base.split("<=")[0]
        if base in PRIMITIVES:
            continue
        if "/" in base:
            dep = normalize_type_name(base)
        else:
            dep = f"{package}/msg/{base}"
        if dep not in deps:
            deps.append(dep)
    return deps


@lru_cache(maxsize=None)
def _read_definition(type_name: str, prefixes: Tuple[Path, ...]) -> str:
    return find_msg_file(type_name, prefixes).read_text(encoding="utf-8")


def collect_definitions(type_name: str, prefixes: Optional[Iterable[Path]] = None
                        ) -> List[Tuple[str, str]]:
    """[(type, .msg text)] for `type_name` first, then each dependency once (depth first)."""
    key = tuple(Path(p) for p in (prefixes if prefixes is not None else ament_prefixes()))
    order: List[Tuple[str, str]] = []
    seen = set()

    def visit(name: str) -> None:
        if name in seen:
            return
        seen.add(name)
        text = _read_definition(name, key)
        order.append((name, text))
        for dep in field_dependencies(text, name.split("/")[0]):
            visit(dep)

    visit(normalize_type_name(type_name))
    return order


def schema_text(type_name: str, prefixes: Optional[Iterable[Path]] = None) -> str:
    """The full `ros2msg` schema of `type_name` (definition + dependencies, rosbag2 layout)."""
    parts = []
    for i, (name, text) in enumerate(collect_definitions(type_name, prefixes)):
        body = text.rstrip("\n") + "\n"
        parts.append(body if i == 0 else f"{SEPARATOR}\nMSG: {name}\n{body}")
    return "".join(parts)


def split_schema(text: str) -> List[Tuple[Optional[str], str]]:
    """Inverse of schema_text: [(type or None for the top level, .msg text)]."""
    out: List[Tuple[Optional[str], str]] = []
    name: Optional[str] = None
    lines: List[str] = []
    it = iter(text.splitlines())
    for line in it:
        if line == SEPARATOR:
            out.append((name, "\n".join(lines)))
            header = next(it, "")
            if not header.startswith("MSG: "):
                raise ValueError(f"schema: expected 'MSG: pkg/msg/Type' after separator, got {header!r}")
            name, lines = header[len("MSG: "):].strip(), []
        else:
            lines.append(line)
    out.append((name, "\n".join(lines)))
    return out
