"""`ros2msg` schema text of a message type, the way rosbag2 stores it in MCAP (no rclpy).

The top-level .msg definition comes first; every dependency follows once, each after a line
of 80 '=' and a line `MSG: pkg/msg/Type`. Definitions are read from the `share/<pkg>/msg`
folders of the ament prefixes (AMENT_PREFIX_PATH, then this interpreter's prefix).

Service introspection topics carry `pkg/srv/Name_Event`, which has no .msg file: its text is
the generated type's (`service_msgs/ServiceEventInfo info`, `Name_Request[<=1] request`,
`Name_Response[<=1] response`), and `pkg/srv/Name_Request` / `_Response` are the two halves
of `share/<pkg>/srv/Name.srv`, so a generic ros2msg decoder can read the events.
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


SERVICE_PARTS = ("_Request", "_Response", "_Event")


def normalize_type_name(type_name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'; 'pkg/srv/Name_Event' (or _Request,
    _Response) as it is; ValueError otherwise."""
    parts = type_name.strip().split("/")
    if len(parts) == 2 and all(parts):
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and all(parts) and parts[1] == "msg":
        return type_name.strip()
    if len(parts) == 3 and all(parts) and parts[1] == "srv" and parts[2].endswith(SERVICE_PARTS):
        return type_name.strip()
    raise ValueError(f"type_name must be 'pkg/msg/Type', 'pkg/Type' or 'pkg/srv/Name_Event' "
                     f"(_Request, _Response), got {type_name!r}")


def _service_part(name: str) -> Tuple[str, str]:
    """'Name_Event' -> ('Name', '_Event')."""
    suffix = next(x for x in SERVICE_PARTS if name.endswith(x))
    return name[: -len(suffix)], suffix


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
    """The .msg file of `type_name` (the .srv file of a service part); FileNotFoundError
    naming the folders searched."""
    pkg, kind, name = normalize_type_name(type_name).split("/")
    file_name = f"{_service_part(name)[0]}.srv" if kind == "srv" else f"{name}.msg"
    searched = []
    for prefix in (prefixes if prefixes is not None else ament_prefixes()):
        candidate = Path(prefix) / "share" / pkg / kind / file_name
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
    text = find_msg_file(type_name, prefixes).read_text(encoding="utf-8")
    pkg, kind, name = type_name.split("/")
    if kind != "srv":
        return text
    base, part = _service_part(name)
    if part == "_Event":
        return (f"service_msgs/ServiceEventInfo info\n{base}_Request[<=1] request\n"
                f"{base}_Response[<=1] response\n")
    lines = text.splitlines(keepends=True)
    cut = next((i for i, ln in enumerate(lines) if ln.strip() == "---"), None)
    if cut is None:
        raise ValueError(f"{type_name}: no '---' line in {find_msg_file(type_name, prefixes)}")
    return _qualify("".join(lines[:cut] if part == "_Request" else lines[cut + 1:]), pkg)


def _qualify(text: str, package: str) -> str:
    """`Cell start` -> `pkg/Cell start`: a service part is named pkg/srv/..., and generic
    decoders would look a bare field type up under that name instead of pkg/msg/."""
    out = []
    for line in text.splitlines(keepends=True):
        token = line.split()[0] if line.strip() and not line.lstrip().startswith("#") else ""
        base = token.split("[")[0].split("<=")[0]
        if base and "/" not in base and "=" not in token and base not in PRIMITIVES:
            line = line.replace(token, f"{package}/{token}", 1)
        out.append(line)
    return "".join(out)


def _resolve(dep: str, owner: str) -> str:
    """A service part's bare `Name_Request`/`_Response` field lives in its package's srv/."""
    pkg, kind, name = dep.split("/")
    if owner.split("/")[1] == "srv" and kind == "msg" and name.endswith(SERVICE_PARTS[:2]):
        return f"{pkg}/srv/{name}"
    return dep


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
            visit(_resolve(dep, name))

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
