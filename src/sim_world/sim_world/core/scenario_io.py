"""Scenario files (YAML or JSON): a ScenarioConfig (`kind: scenario`) or a fixed map
(`kind: fixed_map`). Format: docs/simulator.md. Errors name the file, and the line where
one is known (YAML marks, JSON decode position, or the line of the offending field)."""
from __future__ import annotations

import json
import pathlib
import re

import numpy as np
import yaml

from .config import ConfigError, ScenarioConfig
from .grid_map import GridMap
from .scenario import FixedMap, Task, UavProfile

SUFFIXES = (".yaml", ".yml", ".json")
DATA_DIR = pathlib.Path(__file__).resolve().parent.parent / "data" / "scenarios"
DEFAULT_FILE = DATA_DIR / "paper_default.yaml"
FAMILIES_DIR = DATA_DIR / "families"  # one example scenario per map family (map_families.py)
_MAP_KEYS = {"kind", "name", "grid_size", "obstacles", "restricted", "restricted_mode", "region",
             "starts", "tasks", "uavs", "config"}


class ScenarioFileError(ValueError):
    """A malformed scenario file; .path, .line (1-based or None) and .field (or None)."""

    def __init__(self, path, message: str, line: int | None = None, field: str | None = None):
        where = f"{path}:{line}" if line else str(path)
        super().__init__(f"{where}: {message}")
        self.path, self.line, self.field = str(path), line, field


def _yaml_lines(text: str) -> dict:
    """Dotted field path -> 1-based line of its key, from the YAML node tree."""
    lines: dict = {}

    def walk(node, path):
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                p = f"{path}.{k.value}" if path else str(k.value)
                lines[p] = k.start_mark.line + 1
                walk(v, p)
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                p = f"{path}[{i}]"
                lines[p] = v.start_mark.line + 1
                walk(v, p)

    root = yaml.compose(text, Loader=yaml.SafeLoader)
    if root is not None:
        walk(root, "")
    return lines


def _line_of(field: str | None, lines: dict) -> int | None:
    while field:
        if field in lines:
            return lines[field]
        field = re.sub(r"(\[\d+\]|\.[^.\[\]]*|^[^.\[\]]*)$", "", field)  # drop the last part
    return None


def _parse(path: pathlib.Path):
    text = path.read_text()
    if path.suffix == ".json":
        try:
            return json.loads(text), {}
        except json.JSONDecodeError as e:
            raise ScenarioFileError(path, f"invalid JSON: {e.msg}", e.lineno) from None
    try:
        return yaml.safe_load(text), _yaml_lines(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
        msg = getattr(e, "problem", None) or str(e)
        raise ScenarioFileError(path, f"invalid YAML: {msg}", mark.line + 1 if mark else None) from None


def _cells(value, name: str) -> np.ndarray:
    try:
        out = np.array([[int(c[0]), int(c[1])] for c in value or []], dtype=np.int64).reshape(-1, 2)
        if any(len(c) != 2 for c in value or []):
            raise ValueError
    except (TypeError, ValueError, IndexError):
        raise ConfigError(name, f"must be a list of [x, y] cells, got {value!r}") from None
    return out


def fixed_map_from_dict(d: dict) -> FixedMap:
    """Build a FixedMap from its file form (see docs/simulator.md)."""
    unknown = set(d) - _MAP_KEYS
    if unknown:
        raise ConfigError(sorted(unknown)[0], f"unknown field (allowed: {sorted(_MAP_KEYS)})")
    for key in ("grid_size", "starts", "tasks"):
        if key not in d:
            raise ConfigError(key, "required for kind: fixed_map")
    starts = _cells(d["starts"], "starts")
    tasks_in = d["tasks"]
    if not isinstance(tasks_in, list) or not tasks_in:
        raise ConfigError("tasks", "must be a non-empty list of tasks")
    extra = dict(d.get("config") or {})
    region = d.get("region") or {}
    if not isinstance(region, dict):
        raise ConfigError("region", "must be a mapping {center: [x, y], radius: R}")
    cfg = ScenarioConfig.from_dict({**extra, "grid_size": d["grid_size"], "n_uavs": len(starts),
                                    "n_tasks": len(tasks_in), "obstacle_count": len(d.get("obstacles") or []),
                                    "restricted_mode": d.get("restricted_mode", "hard"),
                                    "region_radius": region.get("radius", 0.0)})
    grid = GridMap.from_cells(cfg.grid_size, _cells(d.get("obstacles"), "obstacles"),
                              _cells(d.get("restricted"), "restricted"), cfg.restricted_mode,
                              region.get("center", [0, 0]), float(region.get("radius", 0.0)))
    tasks = []
    for i, t in enumerate(tasks_in):
        try:
            goal = _cells([t["goal"]], f"tasks[{i}].goal")[0]
            tasks.append(Task(int(t.get("task_id", i)), (int(goal[0]), int(goal[1])), float(t.get("urgency", 1.0)),
                              float(t.get("payload", 1.0)), int(t.get("deadline", cfg.t_max)),
                              float(t.get("value", 1.0))))
        except (KeyError, TypeError, AttributeError):
            raise ConfigError(f"tasks[{i}]", "must be a mapping with a goal [x, y]") from None
        if not 0.0 < tasks[-1].urgency <= 1.0:
            raise ConfigError(f"tasks[{i}].urgency", f"must be in (0, 1], got {tasks[-1].urgency}")
    uavs = None
    if d.get("uavs") is not None:
        uavs = []
        for i, u in enumerate(d["uavs"]):
            try:
                uavs.append(UavProfile(i, str(u["owner_kind"]), float(u["payload_capacity"]),
                                       float(u["energy_capacity"]), float(u["rep_prior"])))
            except (KeyError, TypeError, ValueError):
                raise ConfigError(f"uavs[{i}]", "needs owner_kind, payload_capacity, energy_capacity, "
                                                "rep_prior") from None
            if uavs[-1].energy_capacity <= 0 or not 0 <= uavs[-1].rep_prior <= 1:
                raise ConfigError(f"uavs[{i}]", "energy_capacity must be > 0, rep_prior in [0, 1]")
    return FixedMap(cfg, grid, starts, tuple(tasks), tuple(uavs) if uavs else None, str(d.get("name", "")))


def fixed_map_to_dict(fm: FixedMap) -> dict:
    cfg = fm.config.to_dict()
    for key in ("grid_size", "n_uavs", "n_tasks", "obstacle_count", "obstacle_density", "restricted_mode",
                "region_radius"):
        cfg.pop(key)
    d = {"kind": "fixed_map", "name": fm.name, **fm.grid.to_dict(),
         "starts": fm.starts.tolist(),
         "tasks": [{"task_id": t.task_id, "goal": list(t.goal), "urgency": t.urgency, "payload": t.payload,
                    "deadline": t.deadline, "value": t.value} for t in fm.tasks],
         "config": cfg}
    if fm.uavs:
        d["uavs"] = [{"owner_kind": u.owner_kind, "payload_capacity": u.payload_capacity,
                      "energy_capacity": u.energy_capacity, "rep_prior": u.rep_prior} for u in fm.uavs]
    return d


def load_scenario(path) -> ScenarioConfig | FixedMap:
    """One scenario file -> ScenarioConfig (kind: scenario) or FixedMap (kind: fixed_map)."""
    path = pathlib.Path(path)
    data, lines = _parse(path)
    if not isinstance(data, dict):
        raise ScenarioFileError(path, "top level must be a mapping", 1)
    data = dict(data)
    kind = data.get("kind", "scenario")
    try:
        if kind == "scenario":
            data.pop("kind", None)
            data.pop("name", None)
            return ScenarioConfig.from_dict(data)
        if kind == "fixed_map":
            return fixed_map_from_dict(data)
        raise ConfigError("kind", f"must be 'scenario' or 'fixed_map', got {kind!r}")
    except ConfigError as e:
        field = e.field if kind == "scenario" or e.field in _MAP_KEYS or "[" in e.field else f"config.{e.field}"
        raise ScenarioFileError(path, str(e), _line_of(field, lines), e.field) from None
    except (ValueError, TypeError) as e:
        field = str(e).split(":", 1)[0].strip()
        raise ScenarioFileError(path, str(e), _line_of(field, lines), field) from None


def load_scenarios(path) -> list:
    """A file, or a folder of *.yaml/*.yml/*.json files (sorted by name) -> list of scenarios."""
    path = pathlib.Path(path)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix in SUFFIXES)
        if not files:
            raise ScenarioFileError(path, f"folder holds no scenario files ({', '.join(SUFFIXES)})")
        return [load_scenario(p) for p in files]
    if not path.exists():
        raise ScenarioFileError(path, "no such file or folder")
    return [load_scenario(path)]


def scenario_to_dict(obj) -> dict:
    if isinstance(obj, FixedMap):
        return fixed_map_to_dict(obj)
    if isinstance(obj, ScenarioConfig):
        return {"kind": "scenario", **obj.to_dict()}
    raise TypeError(f"cannot save {type(obj).__name__}")


def save_scenario(obj, path) -> pathlib.Path:
    """Write a ScenarioConfig, FixedMap (or an EpisodeSpec, as its fixed map) as YAML or JSON."""
    path = pathlib.Path(path)
    if hasattr(obj, "to_fixed_map"):
        obj = obj.to_fixed_map()
    d = scenario_to_dict(obj)
    if path.suffix == ".json":
        path.write_text(json.dumps(d, indent=1) + "\n")
    elif path.suffix in (".yaml", ".yml"):
        path.write_text(yaml.safe_dump(d, sort_keys=False, default_flow_style=None))
    else:
        raise ValueError(f"path: suffix must be one of {SUFFIXES}, got {path.suffix!r}")
    return path


def default_scenario() -> ScenarioConfig:
    """The paper's defaults, shipped as data/scenarios/paper_default.yaml."""
    return load_scenario(DEFAULT_FILE)


def family_scenario(family: str) -> ScenarioConfig:
    """The shipped example scenario of a map family (data/scenarios/families/FAMILY.yaml)."""
    path = FAMILIES_DIR / f"{family}.yaml"
    if not path.exists():
        names = sorted(p.stem for p in FAMILIES_DIR.glob("*.yaml"))
        raise ValueError(f"map_family: no example file for {family!r} (have {names})")
    return load_scenario(path)


def resolve_scenarios(path=None, n_uavs: int | None = None) -> list:
    """What a command's --scenario names: a file, a folder, or None for the paper default.

    n_uavs overrides a ScenarioConfig's UAV count; a fixed map must already have that many
    starts (ValueError naming the file otherwise)."""
    sources = load_scenarios(path) if path else [default_scenario()]
    if n_uavs is None:
        return sources
    out = []
    for src in sources:
        if isinstance(src, FixedMap):
            if src.config.n_uavs != n_uavs:
                raise ValueError(f"{src.name or path}: a fixed map with {src.config.n_uavs} UAV starts, "
                                 f"but n_uavs = {n_uavs}")
            out.append(src)
        else:
            out.append(src if src.n_uavs == n_uavs else src.replace(n_uavs=n_uavs))
    return out
