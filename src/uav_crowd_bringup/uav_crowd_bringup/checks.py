"""Everything about a launch that can be checked before a node starts, one problem a line.

Checked against the parameter tables the nodes declare from (uav_crowd_bringup.catalog), so
the launcher and the nodes agree on names, types and ranges. Precedence (docs/running.md):
an explicit `--param` wins over what the launcher derives from its options (`--method`,
`--seed`, ...); the keys every node must agree on (seed, scenario, n_uavs, episodes, method,
record, uav_index) are only set by their options; a `--params-file` value that differs from
what the launcher sets is an error, never silently overridden.
"""
from __future__ import annotations

import argparse
import difflib
import fnmatch
import os
import re
from typing import Optional

from uav_crowd_bringup.launcher import NodeSpec
from uav_crowd_common.params import show_value

NODE_GROUPS = ("world", "orchestrator", "planner", "agents", "viz")
OWNED = {"seed": "--seed", "scenario": "--scenario", "n_uavs": "--uavs", "episodes": "--episodes",
         "method": "--method", "record": "--record", "uav_index": "the launcher (uav_<i>)"}
SYSTEM_NODE = re.compile(r"^(world|orchestrator|planner|recorder|uav_\d+)$")
MAX_DOMAIN_ID = 232   # Fast DDS maps domains 0..232 to ports on Linux


def plan_launch(args: argparse.Namespace) -> tuple[list[NodeSpec], list[str]]:
    """The launch's nodes, their parameters typed by the nodes' descriptors, and every
    problem found (empty: safe to start)."""
    from uav_crowd_bringup.catalog import node_tables
    from uav_crowd_bringup.system import check_live, system_specs

    problems = _option_problems(args)
    if problems:
        return [], problems
    try:   # a bad --method or a --param/--remap that is not NODE:KEY=VALUE
        specs = system_specs(args)
    except SystemExit as err:
        return [], [str(err)]
    tables = node_tables()
    table_of = {s.name: tables[(s.package, s.executable)] for s in specs}
    uavs = _uav_range(args, tables)
    problems += uavs + _typed_params(args, specs, table_of)
    if not uavs:   # else every agent's uav_index would say the same again
        problems += _derived_values(specs, table_of)
    if args.params_file:
        problems += _params_file(args.params_file, specs, table_of)
    problems += _files(args, specs)
    if not problems:
        problems += _policy_modes(specs)
    try:
        check_live(args)
    except ValueError as err:
        problems.append(str(err))
    return specs, problems


def _option_problems(args) -> list[str]:
    out = []
    unknown = sorted(set(args.nodes.split(",")) - set(NODE_GROUPS))
    if unknown:
        out.append(f"--nodes: unknown {', '.join(unknown)} (choose from {','.join(NODE_GROUPS)})")
    domain = getattr(args, "domain_id", None)
    if domain is not None and not 0 <= domain <= MAX_DOMAIN_ID:
        out.append(f"--domain-id {domain}: must be in [0, {MAX_DOMAIN_ID}]")
    if getattr(args, "stop_timeout", 1.0) <= 0:
        out.append(f"--stop-timeout {args.stop_timeout}: must be > 0")
    return out


def _uav_range(args, tables) -> list[str]:
    """--uavs against the world's and the agent's n_uavs, whichever nodes run here."""
    out = []
    for key in (("sim_world", "world_node"), ("uav_agent", "agent")):
        why = tables[key].get("n_uavs").problem(args.uavs)
        if why and not out:
            out.append(f"--uavs {args.uavs}: {why} ({key[1]})")
    if args.episodes < 0 or args.seed < 0:
        out.append(f"--episodes/--seed: must be >= 0, got {args.episodes}/{args.seed}")
    return out


def _typed(param, text: str):
    """A --param value typed by its descriptor (what `-p NAME:=VALUE` would give it)."""
    if param.kind is bool:
        return {"true": True, "false": False}.get(text.lower(), text)
    for kind in (int, float) if param.kind in (int, float) else ():
        try:
            return param.coerce(kind(text))
        except ValueError:
            pass
    return text


def _raw_items(items: list[str]) -> list[tuple[str, str, str, str]]:
    """(item, node, key, value text) of NODE:KEY=VALUE items (shape checked by system_specs)."""
    out = []
    for item in items:
        node, _, rest = item.partition(":")
        key, _, value = rest.partition("=")
        out.append((item, node, key, value))
    return out


def _typed_params(args, specs, table_of) -> list[str]:
    out = []
    names = [s.name for s in specs]
    for item, node, key, text in _raw_items(args.remap):
        if node != "all" and node not in names:
            out.append(f"--remap {item}: {_no_node(node, names)}")
    for item, node, key, text in _raw_items(args.param):
        if node != "all" and node not in names:
            out.append(f"--param {item}: {_no_node(node, names)}")
            continue
        targets = [s for s in specs if node in ("all", s.name) and table_of[s.name].get(key)]
        if not targets:
            out.append(f"--param {item}: {_no_key(key, [table_of[n] for n in names if node in ('all', n)])}")
            continue
        if key in OWNED:
            out.append(f"--param {item}: {key} is set by {OWNED[key]} (every node must agree)")
            continue
        for spec in targets:
            param = table_of[spec.name].get(key)
            spec.parameters[key] = value = _typed(param, text)
            why = param.problem(value)
            if why:
                out.append(f"--param {item}: {why}")
                break
    return out


def _policy_modes(specs) -> list[str]:
    """Each agent's policy reads the observation its obs_mode asks for (the oracle checkpoints
    only where bfs_oracle is asked for by name), said once per (policy, mode)."""
    from uav_agent.core.policy import load_policy, require_mode

    out = []
    for spec in specs:
        p = spec.parameters
        if "policy" not in p or "obs_mode" not in p:
            continue
        try:
            require_mode(load_policy(p["policy"]), p["obs_mode"])
        except ValueError as err:
            if str(err) not in out:
                out.append(str(err))
    return out


def _derived_values(specs, table_of) -> list[str]:
    """What the launcher sets from its options, against the nodes' ranges."""
    out = []
    for spec in specs:
        for key, value in spec.derived.items():
            param = table_of[spec.name].get(key) if key != "n_uavs" else None   # _uav_range
            why = param.problem(value) if param else None
            if why:
                line = f"{OWNED.get(key, '--method')}: {why} ({spec.name})"
                if line not in out:
                    out.append(line)
            elif param:
                spec.parameters[key] = param.coerce(spec.parameters[key])
    return out


def _params_file(path: str, specs, table_of) -> list[str]:
    import yaml

    if not os.path.isfile(path):
        return [f"--params-file {path}: no such file"]
    try:
        with open(path) as f:
            doc = yaml.safe_load(f) or {}
    except (OSError, yaml.YAMLError) as err:
        return [f"--params-file {path}: not readable YAML ({' '.join(str(err).split())})"]
    if not isinstance(doc, dict):
        return [f"--params-file {path}: expected NODE: {{ros__parameters: {{...}}}} entries"]
    out = []
    explicit = {}   # node -> keys given by --param (they win over the file)
    for spec in specs:
        explicit[spec.name] = {k for k in spec.parameters if k not in spec.derived
                               or spec.parameters[k] != spec.derived[k]}
    for pattern, body in doc.items():
        values = body.get("ros__parameters") if isinstance(body, dict) else None
        where = f"--params-file {path}: {pattern}"
        if not isinstance(values, dict):
            out.append(f"{where}: expected a ros__parameters mapping")
            continue
        glob = str(pattern).lstrip("/").replace("**", "*")
        matched = [s for s in specs if fnmatch.fnmatchcase(s.name, glob)]
        if not matched:
            if not SYSTEM_NODE.match(glob):
                out.append(f"{where}: {_no_node(glob, [s.name for s in specs])}")
            continue
        for key, value in values.items():
            having = [s for s in matched if table_of[s.name].get(key)]
            if not having:
                out.append(f"{where}: {_no_key(key, [table_of[s.name] for s in matched])}")
                continue
            for spec in having:
                why = table_of[spec.name].get(key).problem(value, strict=True)
                derived = spec.derived.get(key)
                if why:
                    out.append(f"{where}: {why}")
                elif key in spec.derived and key not in explicit[spec.name] and value != derived:
                    out.append(f"{where}: {key}={show_value(value)} conflicts with {show_value(derived)} set "
                               f"by {OWNED.get(key, '--method')} for {spec.name}: drop one "
                               f"(or use --param {spec.name}:{key}=...)")
                else:
                    continue
                break
    return out


def _files(args, specs) -> list[str]:
    out = []
    if args.scenario:
        if not os.path.exists(args.scenario):
            out.append(f"--scenario {args.scenario}: no such file or folder")
        else:
            from sim_world.core.scenario_io import resolve_scenarios
            try:
                resolve_scenarios(args.scenario, n_uavs=args.uavs or 1)
            except (OSError, ValueError, KeyError) as err:
                out.append(f"--scenario {args.scenario}: {' '.join(str(err).split())}")
    if args.record and os.path.exists(args.record) and not getattr(args, "force", False):
        out.append(f"--record {args.record}: exists; kept (another name, or --force replaces it)")
    groups = set(args.nodes.split(","))
    if (("orchestrator" in groups) != ("agents" in groups)
            and not (os.environ.get("UAV_CROWD_SECRET") or os.environ.get("UAV_CROWD_SECRET_FILE"))
            and not (getattr(args, "keystore", "") or os.environ.get("UAV_CROWD_KEYSTORE"))):   # enclaves hold the keys
        out.append("--nodes: the orchestrator and the agents run in different launches: set "
                   "UAV_CROWD_SECRET or UAV_CROWD_SECRET_FILE, the same for both (a throwaway "
                   "secret is one launch's only; docs/running.md)")
    secret = os.environ.get("UAV_CROWD_SECRET_FILE")
    if secret and not os.environ.get("UAV_CROWD_SECRET") and not os.path.isfile(secret):
        out.append(f"UAV_CROWD_SECRET_FILE={secret}: no such file")
    for spec in specs:
        for key in ("secret_file",):
            value = spec.parameters.get(key)
            if value and not os.path.isfile(value):
                out.append(f"{spec.name}: {key}={value}: no such file")
    return out


def _no_node(node: str, names: list[str]) -> str:
    close = difflib.get_close_matches(node, names + ["all"], n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    return f"no node {node!r} in this launch{hint}; nodes: {', '.join(_short(names))}, all"


def _no_key(key: str, tables) -> str:
    why = next((t.retired_why(key) for t in tables if t.retired_why(key)), None)
    if why:
        return f"no parameter {key!r}: removed ({why})"
    names = sorted({n for t in tables for n in t.names()})
    close = difflib.get_close_matches(key, names, n=1)
    hint = f"did you mean {close[0]}? " if close else ""
    which = "/".join(sorted({t.executable for t in tables}))
    return f"no parameter {key!r} ({hint}`{which} --help` lists them)"


def _short(names: list[str]) -> list[str]:
    agents = [n for n in names if n.startswith("uav_")]
    rest = [n for n in names if not n.startswith("uav_")]
    return rest + ([f"{agents[0]}..{agents[-1]}"] if len(agents) > 1 else agents)


def print_problems(problems: list[str], prog: str = "launch") -> Optional[int]:
    """Each problem on its own line; 2 when there were any (nothing was started)."""
    import sys

    for line in problems:
        print(f"{prog}: error: {line}", file=sys.stderr, flush=True)
    return 2 if problems else None
