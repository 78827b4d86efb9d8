"""The system's launch description: which nodes, with which parameters."""
from __future__ import annotations

import argparse
import os
from collections import defaultdict

from uav_crowd_common import names

from uav_crowd_bringup.campaign import add_campaign_arguments, campaign_method, campaign_parameters
from uav_crowd_bringup.launcher import NodeSpec
from uav_crowd_bringup.operations import add_operations_arguments, operations_launch


def add_system_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--uavs", type=int, default=5, help="number of UAV agent nodes (default 5)")
    parser.add_argument("--params-file", default=None,
                        help="ROS parameters YAML passed to every node (--params-file)")
    parser.add_argument("--param", action="append", default=[], metavar="NODE:KEY=VALUE",
                        help="a parameter for one node (NODE 'all' for every node); repeatable")
    parser.add_argument("--remap", action="append", default=[], metavar="NODE:FROM=TO",
                        help="a remapping for one node ('all' for every node); repeatable")
    parser.add_argument("--nodes", default="world,orchestrator,planner,agents",
                        help="comma-separated subset of world,orchestrator,planner,agents; viz "
                             "starts with the world, or alone as `viz` (a container of its own)")
    parser.add_argument("--method", default="proposed",
                        help="method of uav_crowd_eval.methods (proposed, centralized_ppo, ...)")
    parser.add_argument("--episodes", type=int, default=1, help="episodes the world runs")
    parser.add_argument("--seed", type=int, default=0, help="base seed of every random draw")
    parser.add_argument("--scenario", default="", help="scenario file or folder (default: embedded)")
    parser.add_argument("--record", default="", help="MCAP file the world records every topic to "
                        "(one that exists is kept: the launch is refused unless --force)")
    parser.add_argument("--force", action="store_true", help="replace an existing --record file")
    parser.add_argument("--debug", action="store_true", help="tracebacks instead of one-line errors")
    parser.add_argument("--ledger", default=None, metavar="PATH|none",
                        help="the orchestrator's hash-chained reliability ledger (JSON lines; an "
                             "existing one is verified and appended to); default: beside the "
                             "recording (RECORD.ledger.jsonl), none without a recording")
    parser.add_argument("--no-viz", dest="viz", action="store_false",
                        help="do not start the viz node (standard-type views of the run: /viz/*)")
    parser.add_argument("--keystore", default="", metavar="DIR",
                        help="keystore of `keystore create` (each node reads its enclave); default: "
                             "a throwaway one for this launch (README: Keys and policy)")
    parser.add_argument("--unsigned-for-benchmark", dest="signed", action="store_false",
                        help=argparse.SUPPRESS)   # benchmarks/system_ticks.py only: no keystore
    parser.add_argument("--live", default="", metavar="[HOST:]PORT",
                        help="serve every topic to Foxglove (WebSocket) on HOST:PORT, 127.0.0.1 if no HOST")
    add_operations_arguments(parser)
    add_campaign_arguments(parser)


def ledger_path(args: argparse.Namespace) -> str:
    """Where the orchestrator writes its ledger ('' : none)."""
    if args.ledger is not None:
        return "" if args.ledger.lower() == "none" else args.ledger
    if args.record:
        record = args.record[:-5] if args.record.endswith(".mcap") else args.record
        return record + ".ledger.jsonl"
    return ""


def _parse_value(text: str):
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _per_node(items: list[str], what: str) -> dict[str, dict]:
    table: dict[str, dict] = defaultdict(dict)
    for item in items:
        node, sep, rest = item.partition(":")
        key, eq, value = rest.partition("=")
        if not (sep and eq and key):
            raise SystemExit(f"--{what} {item!r}: expected NODE:KEY=VALUE")
        table[node][key] = _parse_value(value) if what == "param" else value
    return table


def fleet_waits(n_uavs: int) -> dict:
    """The waits of the world, orchestrator and agents above 100 UAVs (nothing is set up to
    100: the nodes' defaults). first_tick_timeout_s N / 10 s: tick 0 waits while every agent
    registers, one service call each (200 took 5-7 s of the default 10 s on a loaded 2-core
    machine). tick_timeout_s N / 50 s: the first busy ticks carry N route requests (the first
    of a 200-UAV episode took 1.5-2.1 s, and one run lost answers at the default 2 s)."""
    return {"first_tick_timeout_s": n_uavs / 10.0, "tick_timeout_s": n_uavs / 50.0} if n_uavs > 100 else {}


def viz_here(args: argparse.Namespace) -> bool:
    """Whether this launch starts the viz node: with the world (unless --no-viz), or named
    alone in --nodes (the viz container of docker/compose.yaml, beside a world without it)."""
    wanted = set(args.nodes.split(","))
    return getattr(args, "viz", True) and bool({"world", "viz"} & wanted)


def system_specs(args: argparse.Namespace) -> list[NodeSpec]:
    """The nodes of a launch (checked by uav_crowd_bringup.checks.plan_launch)."""
    params = _per_node(args.param, "param")
    remaps = _per_node(args.remap, "remap")
    wanted = set(args.nodes.split(","))
    unknown = wanted - {"world", "orchestrator", "planner", "agents", "viz"}
    if unknown:
        raise SystemExit(f"--nodes: unknown {sorted(unknown)}")

    def spec(package, exe, name, node_class, required=False, extra=None):
        merged = {**(extra or {}), **params.get("all", {}), **params.get(name, {})}
        return NodeSpec(package, exe, name, merged, args.params_file,
                        {**remaps.get("all", {}), **remaps.get(name, {})}, required, node_class,
                        dict(extra or {}))

    campaign = getattr(args, "campaign", 0)   # a campaign: its pool, name and rule (campaign.py)
    if campaign and getattr(args, "operations", False):
        raise SystemExit("--campaign and --operations: one at a time (a campaign is of episodes, operations one stream)")
    m = method_parameters(campaign_method(args) if campaign else args.method, args if campaign else None)
    ops = operations_launch(args)   # operations mode: args.scenario is now its scenario file
    episodes = campaign or args.episodes
    episode = {"seed": args.seed, "scenario": args.scenario, "n_uavs": args.uavs, **m["campaign"]["episode"]}
    waits = fleet_waits(args.uavs)
    specs = []
    if "world" in wanted:
        specs.append(spec("sim_world", "world_node", names.NODE_WORLD,
                          "sim_world.node:WorldNode", required=True,
                          extra={**episode, "episodes": episodes, "method": m["name"],
                                 "record": args.record,
                                 # launched without the planner: do not wait for it
                                 **({} if "planner" in wanted else {"wait_for_planner": False}),
                                 "wait_for_viz": bool(getattr(args, "viz", True)), **waits}))
    if viz_here(args):
        # the views go with the world; an observer, started early so that the recorder has its
        # topics before tick 0
        specs.append(spec("sim_world", "viz", names.NODE_VIZ, "sim_world.viz.node:VizNode",
                          extra={**episode, "live": getattr(args, "live", "")}))
    if "orchestrator" in wanted:
        specs.append(spec("edge_orchestrator", "orchestrator", names.NODE_ORCHESTRATOR,
                          "edge_orchestrator.node:OrchestratorNode",
                          extra={"seed": args.seed, "method": m["name"], **m["orchestrator"],
                                 **m["campaign"]["orchestrator"],
                                 "ledger_path": ledger_path(args), **ops, **waits}))
    if "planner" in wanted:
        specs.append(spec("planner_node", "planner", names.NODE_PLANNER,
                          "planner_node.node:PlannerNode",
                          extra={"max_time_budget_s": max(2.0, m["agent"]["planner_budget_s"])}))
    if "agents" in wanted:
        for i in range(args.uavs):
            specs.append(spec("uav_agent", "agent", names.agent_name(i),
                              "uav_agent.node:AgentNode",
                              extra={**episode, "uav_index": i, **m["agent"], **waits}))
    return specs


def check_live(args: argparse.Namespace) -> None:
    """--live: a well-formed address whose port is free; ValueError (one line) otherwise."""
    if not args.live:
        return
    if not viz_here(args):
        raise ValueError("--live needs the viz node, which starts with the world or as --nodes viz "
                         "(drop --no-viz)")
    import socket

    from sim_world.viz.live import parse_address

    host, port = parse_address(args.live)
    probe = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)
    probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)   # only a listener makes it busy
    try:
        probe.bind((host, port))
    except OSError as err:
        raise ValueError(f"--live {args.live}: cannot listen on {host}:{port}: {err.strerror}") from err
    finally:
        probe.close()


def method_parameters(name: str, campaign_args=None) -> dict:
    """The node parameters that make a method of the evaluation (uav_crowd_eval.methods); with
    a campaign's launch options its rules too, and "campaign": what campaign_parameters sets."""
    from uav_crowd_eval.methods import campaign_method as rule, get_method

    try:
        m = rule(name) if campaign_args is not None else get_method(name)
    except ValueError as err:
        raise SystemExit(f"--method: {err}") from err
    return {"name": m.name, "campaign": campaign_parameters(campaign_args, m),
            "orchestrator": {"mode": m.mode, "gating": m.gating,
                             "redispatch_failed": m.redispatch_failed},
            "agent": {"policy": m.policy, "obs_mode": m.obs_mode, "planner": m.planner or "none",
                      "lookahead": m.lookahead, "planner_budget_s": m.planner_budget_s,
                      "takeoff_gap": m.takeoff_gap, "takeoff_clearance": m.takeoff_clearance}}


def system_environment(env: dict, args=None) -> dict:
    """The keys of a launch: the keystore (--keystore, else a throwaway one for this launch,
    which the launcher says it made; none only with the benchmark's switch), and for nodes
    without one the operator secret (the caller's or a throwaway one)."""
    if args is not None and args.keystore and not os.path.isdir(os.path.join(args.keystore, "enclaves")):
        raise SystemExit(f"--keystore: {args.keystore} is not a keystore (make one: keystore create DIR)")
    if args is not None:
        env = {**env, "UAV_CROWD_KEYSTORE": _keystore(env, args)}
        if not env["UAV_CROWD_KEYSTORE"]:
            del env["UAV_CROWD_KEYSTORE"]
    if not (env.get("UAV_CROWD_SECRET") or env.get("UAV_CROWD_SECRET_FILE")):
        import secrets

        env = {**env, "UAV_CROWD_SECRET": secrets.token_hex(32)}
        print("[launch] no UAV_CROWD_SECRET(_FILE) set: made a throwaway operator secret "
              "for this launch", flush=True)
    return env


def _keystore(env: dict, args) -> str:
    """--keystore, else $UAV_CROWD_KEYSTORE, else a throwaway one when this launch runs every
    node (a split launch's parts must share one: unsigned otherwise, as the launcher says)."""
    if not args.signed:
        return ""
    path = args.keystore or env.get("UAV_CROWD_KEYSTORE", "")
    if path or set(args.nodes.split(",")) - {"viz"} < {"world", "orchestrator", "planner", "agents"}:
        if not path:
            print("[launch] a split launch without --keystore: unsigned (give every part the "
                  "same --keystore DIR to sign it)", flush=True)
        return path
    from uav_crowd_bringup.keystore_cli import throwaway_keystore

    return throwaway_keystore(args.uavs)
