"""Property tests (hypothesis) of every message handler of the world, orchestrator, planner and
agent nodes (each node in this process under a keystore, its handlers called directly): for any
message on each topic and service they take, unsigned, forged, signed by an identity the policy
does not permit, or signed by the permitted sender with any fields (NaN, inf, huge, empty,
oversized): the handler never raises; a refused message leaves the node's state unchanged and
is counted once, with the reason of its first bad field when honestly signed; and an honestly
signed message within every limit is admitted."""
from __future__ import annotations

import collections

import pytest
from hypothesis import HealthCheck, Phase, given, settings, strategies as st
from rclpy.parameter import Parameter

from sim_world.conversions import grid_map_to_msg
from sim_world.core.scenario import sample_episode
from sim_world.core.scenario_io import default_scenario
from uav_crowd_common import names
from uav_crowd_common.secure_node import request_digest
from uav_crowd_common.security.framing import BadField
from uav_crowd_common.security.guard import NOT_PERMITTED, REASONS, UNSIGNED
from uav_crowd_common.security.policy import REFUSALS
from uav_crowd_msgs.msg import (AssignmentArray, EpisodeMetrics, GridMap, Seal, SecurityCounters, TaskOutcome,
                                UavAction, UavStatus, WorldTick)
from uav_crowd_msgs.srv import PlanRoute, RegisterUav, SubmitTask

from handler_cases import expected, messages
from security_helpers import completed, sealed, secured_nodes

# no shrinking: a failing example of thousands of items would take minutes to shrink
SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck),
                    phases=(Phase.explicit, Phase.reuse, Phase.generate))
MODES = ("none", "forged", "not_permitted", "honest")


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    """world, orchestrator, planner and uav_0 under one keystore, the test's guards of it, and
    the orchestrator's episode opened by an honest map (grid 20)."""
    from edge_orchestrator.node import OrchestratorNode
    from planner_node.node import PlannerNode
    from sim_world.node import WorldNode
    from uav_agent.node import AgentNode
    nodes, g, context = secured_nodes(tmp_path_factory, {
        "world": lambda c: WorldNode(context=c), "orchestrator": lambda c: OrchestratorNode(context=c),
        "planner": lambda c: PlannerNode(context=c, parameter_overrides=[   # a valid request: quick
            Parameter("max_time_budget_s", value=0.01), Parameter("map_wait_s", value=0.0)]),
        "uav_0": lambda c: AgentNode(context=c)})
    spec = sample_episode(default_scenario(), 0, 0)
    world = nodes["world"]
    world._start_episode()
    world._enter("tick")   # the world waits for episode 0's tick 0 answers
    nodes["orchestrator"]._on_map(sealed(g["world"], names.WORLD_MAP, grid_map_to_msg(
        spec.grid, episode=0, t_max=spec.config.t_max, action_set=spec.config.action_set)))
    assert nodes["orchestrator"].ep is not None
    yield nodes, g, spec.grid.size
    for node in nodes.values():
        node.destroy_node()
    context.try_shutdown()


def _reports(o):
    return (dict(o.counts), {t: {u: len(v) for u, v in d.items()} for t, d in o.ep._msgs.items()},
            sum(map(len, o.early.held.values())))


# node, name, type, handler(node) -> callable(msg), the permitted sender, the field it is bound
# to, a snapshot of the state the handler may change
CASES = {
    "world action": ("world", names.UAV_ACTION, UavAction, lambda n: n._on_action, "uav_0", "uav_id",
                     lambda n: dict(n._answers)),
    "world assignments": ("world", names.ORCH_ASSIGNMENTS, AssignmentArray, lambda n: n._on_assignments,
                          "orchestrator", None, lambda n: (n._assignments, n._phase, n.stepper.tick)),
    "world metrics": ("world", names.ORCH_METRICS, EpisodeMetrics, lambda n: n._on_metrics, "orchestrator",
                      None, lambda n: len(n.metrics)),
    "world refusals": ("world", REFUSALS, SecurityCounters, lambda n: n.refusals._on_counters, "orchestrator",
                       "node", lambda n: dict(n.refusals.latest)),
    "orchestrator map": ("orchestrator", names.WORLD_MAP, GridMap, lambda n: n._on_map, "world", None,
                         lambda n: (n.episode, dict(n.counts))),
    "orchestrator tick": ("orchestrator", names.WORLD_TICK, WorldTick, lambda n: n._on_world_tick, "world",
                          None, lambda n: (n.episode, n.ep.tick, dict(n.counts), dict(n.ep._world))),
    "orchestrator register": ("orchestrator", names.SRV_REGISTER_UAV, RegisterUav.Request,
                              lambda n: lambda r: completed(n._on_register(r, RegisterUav.Response())), "uav_0",
                              "profile.uav_id", lambda n: set(n.orch.registry.uavs)),
    "orchestrator submit": ("orchestrator", names.SRV_SUBMIT_TASK, SubmitTask.Request,
                            lambda n: lambda r: completed(n._on_submit(r, SubmitTask.Response())), "world", None,
                            lambda n: set(n.orch.pool.tasks)),
    "planner map": ("planner", names.WORLD_MAP, GridMap, lambda n: n._on_map, "world", None, lambda n: n._map),
    "planner route": ("planner", names.SRV_PLAN_ROUTE, PlanRoute.Request,
                      lambda n: lambda r: completed(n._on_plan(r, PlanRoute.Response())), "uav_0", None,
                      lambda n: n.requests_served),
    "agent map": ("uav_0", names.WORLD_MAP, GridMap, lambda n: n._on_map, "world", None,
                  lambda n: (n.ep and n.ep.k, n._map_version)),
    "agent tick": ("uav_0", names.WORLD_TICK, WorldTick, lambda n: n._on_tick, "world", None,
                   lambda n: (len(n._early), len(n._queue), n.ep and n.ep.tick)),
    "agent assignments": ("uav_0", names.ORCH_ASSIGNMENTS, AssignmentArray, lambda n: n._on_assignments,
                          "orchestrator", None, lambda n: dict(n._early_assignments)),
}
SIDE = {names.SRV_REGISTER_UAV: "request", names.SRV_SUBMIT_TASK: "request", names.SRV_PLAN_ROUTE: "request"}


def _set(msg, path: str, value) -> None:
    *head, last = path.split(".")
    for part in head:
        msg = getattr(msg, part)
    setattr(msg, last, value)


def _seal(msg, mode: str, g, signer: str, bind, name: str, bound: bytes = b"") -> str:
    """Seal msg as `mode` says; the mode it got ("none" for what no sender can seal: over 1 MiB)."""
    msg.seal = Seal()
    if mode == "forged":
        msg.seal = Seal(signer=signer, seq=2**62, signature="ab" * 64)
    elif mode != "none":
        other = "planner" if signer.startswith("uav_") else "uav_1"
        if bind:   # the message speaks for the permitted sender; "not_permitted": another signs it
            _set(msg, bind, signer)
        try:
            sealed(g[signer if mode == "honest" else other], name, msg, bound)
        except BadField:
            return "none"
    return mode


def _verdict(node, count_before, mode, msg, name, grid):
    """The reasons counted since count_before; the reason the case must have."""
    counts = node.secure.guard.counts
    added = {r: counts[r] - count_before[r] for r in REASONS if counts[r] != count_before[r]}
    rule = node.secure.guard.policy.rule(name)
    want = {"none": UNSIGNED, "not_permitted": NOT_PERMITTED}.get(mode)
    if mode == "honest":
        want = expected(msg, rule, grid)
    return added, want


@pytest.mark.parametrize("case", sorted(CASES))
def test_every_handler_refuses_and_counts_what_is_not_valid_and_signed(rig, case):
    nodes, g, grid = rig
    who, name, msg_type, handler_of, signer, bind, state = CASES[case]
    node = nodes[who]
    handler = handler_of(node)

    @SETTINGS
    @given(msg=messages(msg_type), mode=st.sampled_from(MODES))
    def run(msg, mode):
        if who == "orchestrator" and name in SIDE:   # a request of the current episode: else it
            msg.episode = node.episode                # waits for that episode's map, or is stale
        mode = _seal(msg, mode, g, signer, bind, name)
        before, count_before = state(node), collections.Counter(node.secure.guard.counts)
        grid = node.secure.limits.grid_of(msg)
        handler(msg)   # never raises
        added, want = _verdict(node, count_before, mode, msg, name, grid)
        if mode == "honest" and want is None:
            assert not added, (case, added)
            return
        assert state(node) == before, (case, mode)
        assert sum(added.values()) == 1, (case, mode, added)
        assert want is None or added == {want: 1}, (case, mode, added, want)

    run()


@SETTINGS
@given(msg=messages(UavStatus), kind=st.sampled_from(["status", "outcome"]), current=st.booleans())
def test_a_report_with_a_bad_field_or_no_valid_credential_never_reaches_the_episode(rig, msg, kind, current):
    nodes, _, _ = rig
    o = nodes["orchestrator"]
    if kind == "outcome":   # the same fields drawn, as an outcome
        msg = TaskOutcome(uav_id=msg.uav_id, episode=msg.episode, tick=msg.tick, task_id=msg.task_id,
                          seq=msg.seq, signature=msg.signature)
    if current:
        msg.episode = o.episode
    before, count_before = _reports(o), collections.Counter(o.secure.guard.counts)
    o._on_report(msg, kind)
    after = _reports(o)
    assert after[1] == before[1]   # nothing offered to the episode
    added = sum(o.secure.guard.counts.values()) - sum(count_before.values())
    # another episode's report: held (bounded) until its registry can check it, or stale
    assert added == 1 if current else added <= 1


@SETTINGS
@given(res=messages(PlanRoute.Response), mode=st.sampled_from(MODES))
def test_the_agent_follows_only_a_planner_reply_signed_for_its_request(rig, res, mode):
    nodes, g, _ = rig
    agent = nodes["uav_0"]
    req = sealed(g["uav_0"], names.SRV_PLAN_ROUTE, PlanRoute.Request(time_budget_s=0.5))
    mode = _seal(res, mode, g, "planner", None, names.SRV_PLAN_ROUTE, request_digest(req))
    count_before = collections.Counter(agent.secure.guard.counts)
    trusted = agent.secure.admit_reply(names.SRV_PLAN_ROUTE, res, req)
    rule = agent.secure.guard.policy.rule(names.SRV_PLAN_ROUTE)
    want = expected(res, rule, agent.secure.limits.grid_of(res)) if mode == "honest" else "refused"
    assert trusted == (want is None)
    added = {r: agent.secure.guard.counts[r] - count_before[r] for r in REASONS
             if agent.secure.guard.counts[r] != count_before[r]}
    assert sum(added.values()) == (0 if trusted else 1)
    if mode == "honest" and want is not None:
        assert added == {want: 1}


def test_a_planner_reply_is_always_sealed_even_when_it_refuses(rig):
    nodes, g, _ = rig
    res = completed(nodes["planner"]._on_plan(PlanRoute.Request(), PlanRoute.Response()))
    assert not res.success and res.seal.signer == "planner"
    assert res.message == "refused (unsigned): /planner/plan_route: no seal"   # told why


class _Episode:
    """The agent core's side of a route answer, recorded: a route, or a fallback (its reason)."""

    def __init__(self):
        self.routes, self.fallbacks, self.warnings, self.pending = [], [], [], None

    def on_route(self, token, route, why=""):
        self.routes.append(route)
        return False

    def route_failed(self, token, why):
        self.fallbacks.append(why)
        return False


@pytest.mark.parametrize("signer", ["planner", "planner, for another request", "uav_1", "nobody"])
def test_a_route_not_signed_by_the_planner_for_this_request_is_never_flown(rig, signer):
    from rclpy.task import Future

    from uav_crowd_msgs.msg import Cell

    nodes, g, _ = rig
    agent = nodes["uav_0"]
    req = sealed(g["uav_0"], names.SRV_PLAN_ROUTE, PlanRoute.Request(start=Cell(x=1, y=1), goal=Cell(x=5, y=5),
                                                                     time_budget_s=0.5))
    other = sealed(g["uav_0"], names.SRV_PLAN_ROUTE, PlanRoute.Request(start=Cell(x=2, y=1), goal=Cell(x=5, y=5),
                                                                       time_budget_s=0.5))
    res = PlanRoute.Response(success=True, waypoints=[Cell(x=1, y=1), Cell(x=0, y=0), Cell(x=5, y=5)])
    if signer != "nobody":   # a detour through the corner
        sealed(g[signer.split(",")[0]], names.SRV_PLAN_ROUTE, res, request_digest(other if "another" in signer else req))
    future = Future()
    future.set_result(res)
    saved, agent.ep, agent._plan_future = agent.ep, _Episode(), (7, future)
    try:
        agent._planned(7, future, req)
        flown, fallbacks = agent.ep.routes, agent.ep.fallbacks
    finally:
        agent.ep = saved
    # a refused reply is the planner's failure: the policy alone, counted as a fallback
    assert flown == ([[(1, 1), (0, 0), (5, 5)]] if signer == "planner" else [])
    assert fallbacks == ([] if signer == "planner" else ["reply refused (not sealed by the planner)"])
