"""The UAV agent node in this process against a test-double world and orchestrator: a probe
node publishing hand-built /world/map, WorldTick and AssignmentArray, and fake RegisterUav /
PlanRoute services. Checks the lockstep protocol of docs/lockstep.md from the agent's side."""
from __future__ import annotations

import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from builtin_interfaces.msg import Time
from rclpy.parameter import Parameter

from edge_orchestrator.conversions import outcome_envelope, status_envelope
from edge_orchestrator.core.credentials import CredentialAuthority, verify_message
from sim_world.conversions import grid_map_to_msg, tick_msg
from sim_world.core.lockstep import Intent, WorldStepper
from sim_world.core.observation import ObservationSpec, build_observations, observe, observe_one
from sim_world.core.distance import distance_field
from sim_world.core.scenario import rng_for, sample_episode
from sim_world.core.scenario_io import default_scenario, save_scenario
from uav_agent import conversions as conv
from uav_agent.core.policy import load_policy
from uav_agent.node import AgentNode
from uav_crowd_common import names, qos
from uav_crowd_msgs.msg import (AssignmentArray, Cell, GridMap as GridMapMsg, TaskAssignment, TaskOutcome,
                                UavAction, UavObservation, UavStatus, WorldTick)
from uav_crowd_msgs.srv import PlanRoute, RegisterUav

SECRET = "agent-node-test-secret-0123456789"
N, SEED, ME = 3, 0, 1
CFG = default_scenario().replace(n_uavs=N)
EDGE, LOCAL = ObservationSpec("bfs_oracle"), ObservationSpec("local", 3)


class Rig:
    """Probe node (the world and orchestrator side) and the agent under test on one executor."""

    def __init__(self, context):
        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.probe = rclpy.create_node("agent_probe", context=context)
        self.executor.add_node(self.probe)
        self.pub_map = self.probe.create_publisher(GridMapMsg, names.WORLD_MAP, qos.MAP)
        self.pub_tick = self.probe.create_publisher(WorldTick, names.WORLD_TICK, qos.LOCKSTEP)
        self.pub_assign = self.probe.create_publisher(AssignmentArray, names.ORCH_ASSIGNMENTS, qos.LOCKSTEP)
        self.got = []   # (topic, msg) in arrival order
        for msg_type, topic, profile in ((UavStatus, names.UAV_STATUS, qos.status(1.0)),
                                         (TaskOutcome, names.UAV_OUTCOME, qos.LOCKSTEP),
                                         (UavAction, names.UAV_ACTION, qos.LOCKSTEP)):
            self.probe.create_subscription(msg_type, topic, lambda m, t=topic: self.got.append((t, m)), profile)
        self.registrations = []
        self.plans = []
        self.extra_nodes, self.threads = [], []
        self.agent = None

    def serve_register(self, node=None):
        def on_register(req, res):
            self.registrations.append(req)
            res.accepted, res.rep = True, 0.75
            return res
        return (node or self.probe).create_service(RegisterUav, names.SRV_REGISTER_UAV, on_register,
                                                   qos_profile=qos.SERVICE)

    def serve_plan(self, route=None, delay_s=0.0):
        """A fake planner; with delay_s it answers from its own thread that late."""
        def on_plan(req, res):
            self.plans.append(req)
            time.sleep(delay_s)
            res.success = True
            res.waypoints = [Cell(x=int(x), y=int(y)) for x, y in route]
            return res
        if not delay_s:
            return self.probe.create_service(PlanRoute, names.SRV_PLAN_ROUTE, on_plan, qos_profile=qos.SERVICE)
        node = rclpy.create_node("slow_planner", context=self.context)
        node.create_service(PlanRoute, names.SRV_PLAN_ROUTE, on_plan, qos_profile=qos.SERVICE)
        ex = SingleThreadedExecutor(context=self.context)
        ex.add_node(node)
        stop = threading.Event()
        thread = threading.Thread(target=lambda: [ex.spin_once(timeout_sec=0.02) for _ in iter(stop.is_set, True)])
        thread.start()
        self.extra_nodes.append((node, ex, stop, thread))

    def start_agent(self, index=ME, **params):
        # the oracle checkpoint: these tests compute its observation by hand (the default is ppo8_local)
        base = dict(uav_index=index, n_uavs=N, seed=SEED, planner="none", tick_timeout_s=5.0,
                    policy="ppo8_oracle", lookahead=3)
        base.update(params)
        base.setdefault("obs_mode", "bfs_oracle" if base["policy"].endswith("_oracle") else "local")
        self.agent = AgentNode(f"uav_{index}", context=self.context,
                               parameter_overrides=[Parameter(k, value=v) for k, v in base.items()])
        self.executor.add_node(self.agent)
        return self.agent

    def spin(self, spin_until, pred, timeout_s=10.0):
        return spin_until(self.executor, pred, timeout_s=timeout_s)

    def connect(self, spin_until):
        ok = self.spin(spin_until, lambda: self.pub_tick.get_subscription_count() > 0
                       and self.pub_assign.get_subscription_count() > 0
                       and all(s.get_publisher_count() > 0 for s in self.probe.subscriptions))
        assert ok, "agent and probe never matched"

    def of(self, topic, **match):
        return [m for t, m in self.got if t == topic and all(getattr(m, k) == v for k, v in match.items())]

    def close(self):
        for node, ex, stop, thread in self.extra_nodes:
            stop.set()
            thread.join()
            ex.remove_node(node)
            node.destroy_node()
        for node in (self.agent, self.probe):
            if node is not None:
                self.executor.remove_node(node)
                node.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def rig(ros_context, monkeypatch):
    monkeypatch.setenv("UAV_CROWD_SECRET", SECRET)
    monkeypatch.delenv("UAV_CROWD_SECRET_FILE", raising=False)
    r = Rig(ros_context)
    yield r
    r.close()


def map_msg(spec, k):
    return grid_map_to_msg(spec.grid, episode=k, t_max=spec.config.t_max, action_set=spec.config.action_set)


def world_tick(spec, k, t, cells=None, active=(), alive=None, flags=None, energy=None):
    """A hand-built WorldTick: cells (default: the starts), `active` UAV indices, per-UAV flags."""
    cells = cells or [tuple(c) for c in spec.starts.tolist()]
    views = []
    for i, c in enumerate(cells):
        f = (flags or {}).get(i, {})
        views.append(UavObservation(uav_id=f"uav_{i}", cell=Cell(x=int(c[0]), y=int(c[1])),
                                    energy=1.0 if energy is None else energy[i],
                                    in_contact=bool(t < spec.dropout_tick[i]), alive=True if alive is None else bool(alive[i]),
                                    active=i in active, **f))
    return WorldTick(episode=k, tick=t, t_max=spec.config.t_max, map_version=k + 1, uavs=views)


def assignments(k, t, assign=(), withdraw=(), done=False, spec=None):
    def entry(uav, task):
        goal = spec.tasks[int(task[4:])].goal if spec is not None else (0, 0)
        return TaskAssignment(episode=k, tick=t, uav_id=f"uav_{uav}", task_id=task, goal=Cell(x=goal[0], y=goal[1]))
    return AssignmentArray(episode=k, tick=t, episode_done=done, assignments=[entry(*a) for a in assign],
                           withdrawals=[entry(*w) for w in withdraw])


def start_episode(rig, spin_until, spec, k=0):
    rig.pub_map.publish(map_msg(spec, k))
    assert rig.spin(spin_until, lambda: rig.agent.ep is not None and rig.agent.ep.k == k and rig.agent.ep.registered)


def registered_agent(rig, spin_until):
    """The agent under test, registered for episode 0 of the default scenario: (agent, spec)."""
    rig.serve_register()
    agent = rig.start_agent()
    rig.connect(spin_until)
    spec = sample_episode(CFG, SEED, 0)
    start_episode(rig, spin_until, spec)
    return agent, spec


def answer(rig, spin_until, tick, arr, timeout_s=5.0, statuses=1, outcomes=0):
    """Publish WorldTick and AssignmentArray of a tick; the agent's action for it (or None),
    once that and `statuses` statuses and `outcomes` outcomes of the tick have come."""
    n = len(rig.of(names.UAV_ACTION))
    rig.pub_tick.publish(tick)
    if arr is not None:
        rig.pub_assign.publish(arr)
    rig.spin(spin_until, lambda: len(rig.of(names.UAV_ACTION)) > n
             and len(rig.of(names.UAV_STATUS, tick=tick.tick)) >= statuses
             and len(rig.of(names.UAV_OUTCOME, tick=tick.tick)) >= outcomes, timeout_s)
    acts = rig.of(names.UAV_ACTION)[n:]
    return acts[-1] if acts else None


def expected_action(spec, cell, goal, others, energy=1.0, policy="ppo8_oracle"):
    blocked = spec.grid.blocked()
    obs = observe_one(blocked, cell, goal, energy, None, others, distance_field(~blocked, goal, 8))
    return int(load_policy(policy).act(obs[None])[0]), obs


def test_registers_each_episode_and_queues_ticks_until_registered(rig, spin_until):
    agent = rig.start_agent()
    rig.connect(spin_until)
    spec0 = sample_episode(CFG, SEED, 0)
    rig.pub_map.publish(map_msg(spec0, 0))
    rig.pub_tick.publish(world_tick(spec0, 0, 0))
    rig.spin(spin_until, lambda: False, timeout_s=0.4)   # no orchestrator yet: nothing answered
    assert rig.of(names.UAV_STATUS) == [] and not agent.ep.registered
    rig.serve_register()
    assert rig.spin(spin_until, lambda: len(rig.of(names.UAV_STATUS, tick=0)) == 1)
    req = rig.registrations[0]
    prof = spec0.uavs[ME]
    assert req.episode == 0 and req.profile.uav_id == "uav_1"
    assert req.profile.owner_kind == conv.OWNER_CODES[prof.owner_kind]
    assert req.profile.energy_capacity == pytest.approx(prof.energy_capacity)
    assert req.profile.rep_prior == pytest.approx(prof.rep_prior)
    CredentialAuthority(SECRET.encode()).verify_token(req.credential, "uav_1")   # raises if not
    spec1 = sample_episode(CFG, SEED, 1)
    start_episode(rig, spin_until, spec1, k=1)
    assert [r.episode for r in rig.registrations] == [0, 1]
    assert rig.registrations[1].profile.payload_capacity_kg == pytest.approx(spec1.uavs[ME].payload_capacity)
    assert agent.stats["registrations"] == 2


def test_answers_a_tick_with_a_signed_status_then_an_action(rig, spin_until):
    agent, spec = registered_agent(rig, spin_until)
    act = answer(rig, spin_until, world_tick(spec, 0, 0, energy=[1.0, 0.9, 1.0]), assignments(0, 0))
    assert act is not None and act.tick == 0 and act.uav_id == "uav_1" and not act.flying
    kinds = [t for t, m in rig.got if t != names.UAV_STATUS or m.tick == 0]
    assert kinds == [names.UAV_STATUS, names.UAV_ACTION]
    st = rig.of(names.UAV_STATUS)[0]
    assert (st.cell.x, st.cell.y) == tuple(spec.starts[ME]) and st.energy == pytest.approx(0.9)
    assert st.state == UavStatus.STATE_IDLE and st.task_id == "" and st.payload_kg == 0.0 and st.rep == 0.75
    key = CredentialAuthority(SECRET.encode()).verify_token(agent.participant.credential.token, "uav_1")
    env = status_envelope(st)
    assert verify_message(key, "uav_1", env.seq, env.payload, env.signature, 0) == st.seq
    # an assignment: the next action flies to the task goal with new_target, as the policy says
    act = answer(rig, spin_until, world_tick(spec, 0, 1), assignments(0, 1, assign=[(ME, "task0")], spec=spec))
    want, _ = expected_action(spec, tuple(spec.starts[ME]), spec.tasks[0].goal, [])   # nobody else in the air
    assert act.flying and act.new_target and (act.target.x, act.target.y) == spec.tasks[0].goal
    assert act.action == want and not act.used_planner
    act = answer(rig, spin_until, world_tick(spec, 0, 2, active=[ME]), assignments(0, 2))
    assert act.flying and not act.new_target
    # no AssignmentArray: the agent acts on its current mission after tick_timeout_s (counted)
    agent.set_parameters([Parameter("tick_timeout_s", value=0.2)])
    act = answer(rig, spin_until, world_tick(spec, 0, 3, active=[ME]), None)
    assert act is not None and act.tick == 3 and act.flying and agent.stats["assignment_timeouts"] == 1


def test_reports_the_outcome_of_a_reached_or_crashed_task(rig, spin_until):
    agent, spec = registered_agent(rig, spin_until)
    answer(rig, spin_until, world_tick(spec, 0, 0), assignments(0, 0, assign=[(ME, "task0")], spec=spec))
    goal = spec.tasks[0].goal
    cells = [tuple(c) for c in spec.starts.tolist()]
    cells[ME] = goal
    act = answer(rig, spin_until, world_tick(spec, 0, 1, cells=cells, flags={ME: dict(reached=True, collided=True)},
                                             energy=[1.0, 0.8, 1.0]), assignments(0, 1), statuses=2, outcomes=1)
    assert not act.flying
    st_task, st_tick = rig.of(names.UAV_STATUS, tick=1)
    (out,) = rig.of(names.UAV_OUTCOME)
    assert st_task.task_id == "task0" and st_task.payload_kg == pytest.approx(spec.tasks[0].payload)
    assert out.task_id == "task0" and out.success and out.collision and not out.dropout and out.tick == 1
    assert out.steps == 1 and out.energy_used == pytest.approx(0.2)
    assert st_tick.task_id == "" and st_tick.state == UavStatus.STATE_IDLE and st_tick.payload_kg == 0.0
    assert st_task.seq < out.seq < st_tick.seq
    key = CredentialAuthority(SECRET.encode()).verify_token(agent.participant.credential.token, "uav_1")
    env = outcome_envelope(out)
    verify_message(key, "uav_1", env.seq, env.payload, env.signature, 0)
    # a crash ends the next task as a failure and grounds the UAV (no longer available)
    answer(rig, spin_until, world_tick(spec, 0, 2, cells=cells), assignments(0, 2, assign=[(ME, "task1")], spec=spec))
    answer(rig, spin_until, world_tick(spec, 0, 3, cells=cells, alive=[True, False, True],
                                       flags={ME: dict(collided=True, crashed=True)}), assignments(0, 3),
           statuses=2, outcomes=1)
    out = rig.of(names.UAV_OUTCOME)[-1]
    assert out.task_id == "task1" and not out.success and out.collision
    assert rig.of(names.UAV_STATUS, tick=3)[-1].state == UavStatus.STATE_STOPPED
    assert agent.stats["outcomes"] == 2


def test_follows_the_planner_route_lookahead_cells_ahead(rig, spin_until):
    rig.serve_register()
    spec = sample_episode(CFG, SEED, 0)
    s, goal = tuple(int(v) for v in spec.starts[ME]), spec.tasks[0].goal
    route = [s] + [(s[0], s[1] - d) for d in range(1, 6)] + [goal]   # a made-up route
    rig.serve_plan(route)
    agent = rig.start_agent(planner="GA_ACO", lookahead=3)
    rig.connect(spin_until)
    start_episode(rig, spin_until, spec)
    act = answer(rig, spin_until, world_tick(spec, 0, 0), assignments(0, 0, assign=[(ME, "task0")], spec=spec))
    (req,) = rig.plans
    assert req.algorithm == PlanRoute.Request.ALGO_GA_ACO and req.map_version == spec.grid.version
    assert (req.start.x, req.start.y) == s and (req.goal.x, req.goal.y) == goal
    assert req.time_budget_s == pytest.approx(5.0)
    assert req.seed == int(rng_for(SEED, 0, "planner", ME).integers(0, 2**31 - 1))
    want, obs = expected_action(spec, s, route[3], [])
    assert act.used_planner and act.new_target and (act.target.x, act.target.y) == goal
    np.testing.assert_array_equal(agent.last_obs, obs)
    assert act.action == want
    # at route cell 2 the local goal is route cell 5
    cells = [tuple(c) for c in spec.starts.tolist()]
    cells[ME] = route[2]
    answer(rig, spin_until, world_tick(spec, 0, 1, cells=cells, active=[ME]), assignments(0, 1))
    _, obs = expected_action(spec, route[2], route[5], [])
    np.testing.assert_array_equal(agent.last_obs[:6], obs[:6])
    assert agent.stats["plans"] == 1 and agent.stats["planner_fallbacks"] == 0


@pytest.mark.parametrize("present", [False, True])
def test_falls_back_to_the_policy_alone_when_the_planner_is_absent_or_slow(rig, spin_until, present):
    rig.serve_register()
    spec = sample_episode(CFG, SEED, 0)
    if present:
        rig.serve_plan([tuple(spec.starts[ME]), spec.tasks[0].goal], delay_s=1.5)
    agent = rig.start_agent(planner="GA_ACO", planner_timeout_s=0.2)
    rig.connect(spin_until)
    if present:
        assert rig.spin(spin_until, agent.plan_client.service_is_ready)
    start_episode(rig, spin_until, spec)
    t0 = time.monotonic()
    act = answer(rig, spin_until, world_tick(spec, 0, 0), assignments(0, 0, assign=[(ME, "task0")], spec=spec))
    waited = time.monotonic() - t0
    assert act is not None and act.flying and not act.used_planner and act.new_target
    assert waited < 1.2, f"waited {waited:.2f} s for the planner"
    assert agent.stats["planner_fallbacks"] == 1 and len(rig.plans) == int(present)
    want, _ = expected_action(spec, tuple(spec.starts[ME]), spec.tasks[0].goal, [])
    assert act.action == want
    # the late answer is ignored and the next tick is answered as usual
    act = answer(rig, spin_until, world_tick(spec, 0, 1, active=[ME]), assignments(0, 1))
    assert act.tick == 1 and agent.ep.mission.route is None


def test_goes_silent_for_good_at_its_dropout_tick(rig, spin_until, tmp_path):
    cfg = CFG.replace(p_drop=1.0, t_max=30)
    path = save_scenario(cfg, tmp_path / "drop.yaml")
    spec = sample_episode(cfg, SEED, 0)
    me = int(np.argmin(np.where(spec.dropout_tick >= 2, spec.dropout_tick, 10**9)))
    drop = int(spec.dropout_tick[me])
    assert 2 <= drop < 30
    rig.serve_register()
    rig.start_agent(index=me, scenario=str(path))
    rig.connect(spin_until)
    start_episode(rig, spin_until, spec)
    for t in range(drop):
        assert answer(rig, spin_until, world_tick(spec, 0, t), assignments(0, t)) is not None
    n = len(rig.got)
    for t in (drop, drop + 1):
        assert answer(rig, spin_until, world_tick(spec, 0, t), assignments(0, t), timeout_s=0.4) is None
    assert len(rig.got) == n   # no status, no action


@pytest.mark.parametrize("policy", ["ppo8_oracle", "ppo8_local"])
def test_observation_equals_the_runner_row(rig, spin_until, policy):
    """Tick 1 of a real world stepper: UAV 0 loses its task, UAV 2 takes one; the agent's
    observation, in its checkpoint's mode, is the runner's observe() row of the world after
    the runner's calls."""
    rig.serve_register()
    agent = rig.start_agent(policy=policy)
    assert agent.obs_spec == ObservationSpec(*{"ppo8_oracle": ("bfs_oracle", None), "ppo8_local": ("local", 3)}[policy], 8)
    rig.connect(spin_until)
    spec = sample_episode(CFG, SEED, 0)
    stepper = WorldStepper(spec)
    start_episode(rig, spin_until, spec)
    arr = assignments(0, 0, assign=[(0, "task1"), (ME, "task0")], spec=spec)
    act = answer(rig, spin_until, tick_msg(stepper, 0, Time()), arr)
    g0, g1 = spec.tasks[1].goal, spec.tasks[0].goal
    # UAV 0 moves as UAV 1 does: it stays its neighbour
    stepper.step({0: Intent(act.action, True, True, g0), ME: Intent(act.action, True, True, g1), 2: Intent(0, False)})
    views = tick_msg(stepper, 0, Time()).uavs
    arr = assignments(0, 1, assign=[(2, "task2")], withdraw=[(0, "task1")], spec=spec)
    answer(rig, spin_until, tick_msg(stepper, 0, Time()), arr)
    w = stepper.world   # the runner's calls at this tick: withdraw (deactivate), assign (target, activate)
    w.deactivate([0], [0])
    w.set_targets(np.array([spec.tasks[2].goal]), 0.0, env_ids=[0], uav_ids=[2])
    w.activate([0], [2])
    row = observe(w, agent.obs_spec)[0, ME]
    np.testing.assert_array_equal(agent.last_obs, row)
    if policy != "ppo8_oracle":
        return
    blocked = spec.grid.blocked()
    stale = conv.observation(spec.grid, views, ME, g1, EDGE, lambda g: distance_field(~blocked, g, 8))  # the tick's dispatch ignored
    assert stale[14:22].sum() > 0 and not np.array_equal(stale, row)


def test_observation_function_matches_build_observations_on_random_states():
    rng = np.random.default_rng(5)
    spec = sample_episode(CFG.replace(n_uavs=5), SEED, 2)
    stepper = WorldStepper(spec)
    w = stepper.world
    blocked = spec.grid.blocked()
    for t in range(12):
        enabled_before = w.enabled[0].copy()
        withdrawn = [j for j in range(5) if enabled_before[j] and rng.random() < 0.2]
        assigned = [j for j in range(5) if j not in withdrawn and not enabled_before[j] and rng.random() < 0.4]
        views = tick_msg(stepper, 0, Time()).uavs
        for j in withdrawn:
            w.deactivate([0], [j])
        for j in assigned:
            w.set_targets(np.array([spec.tasks[j % 3].goal]), 0.0, env_ids=[0], uav_ids=[j])
            w.activate([0], [j])
        rows, local_rows = build_observations(w), observe(w, LOCAL)
        for i in range(5):
            goal = tuple(int(v) for v in w.targets[0, i])
            o = conv.observation(spec.grid, views, i, goal, EDGE, lambda g: distance_field(~blocked, g, 8),
                                 withdrawn, assigned)
            np.testing.assert_array_equal(o, rows[0, i])
            local = conv.observation(spec.grid, views, i, goal, LOCAL, None, withdrawn, assigned)
            np.testing.assert_array_equal(local, local_rows[0, i])
        acts = {j: Intent(int(rng.integers(0, 8)), bool(w.enabled[0, j])) for j in range(5)}
        stepper.step(acts)


def test_parameters_are_checked(ros_context, monkeypatch):
    monkeypatch.setenv("UAV_CROWD_SECRET", SECRET)
    with pytest.raises(ValueError, match="uav_index"):
        AgentNode("uav_2", context=ros_context, parameter_overrides=[Parameter("uav_index", value=1)])
    with pytest.raises(ValueError, match="uav_index"):
        AgentNode("uav_7", context=ros_context, parameter_overrides=[Parameter("uav_index", value=7),
                                                                      Parameter("n_uavs", value=5)])
    with pytest.raises(ValueError, match=r"policy: ppo4_oracle: .*checkpoint \(mode=bfs_oracle.*A4\).*wanted .*A8.*action_set differ"):
        AgentNode("uav_0", context=ros_context, parameter_overrides=[Parameter("policy", value="ppo4_oracle"),
                                                                      Parameter("obs_mode", value="bfs_oracle")])
    with pytest.raises(ValueError, match=r"obs_mode: 'local' is asked for, but policy ppo8_oracle reads 'bfs_oracle'"):
        AgentNode("uav_0", context=ros_context, parameter_overrides=[Parameter("policy", value="ppo8_oracle")])


def test_the_default_agent_flies_the_papers_observation(ros_context, monkeypatch):
    """With no policy parameter an agent flies ppo8_local (the `local` o_t) two route cells
    ahead, the default of every method; the oracle checkpoint flies only when named."""
    monkeypatch.setenv("UAV_CROWD_SECRET", SECRET)
    agent = AgentNode("uav_0", context=ros_context)
    try:
        assert agent.get_parameter("policy").value == "ppo8_local"
        assert agent.get_parameter("lookahead").value == 2
        assert agent.obs_spec == ObservationSpec("local", 3, 8)
    finally:
        agent.destroy_node()
