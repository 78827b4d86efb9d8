"""The orchestrator node follows the world's ticks (docs/lockstep.md), in-process on a private context."""
from __future__ import annotations

import numpy as np
import pytest

from uav_crowd_msgs.msg import AssignmentArray, EpisodeMetrics, PaymentArray, UavProfile, UavStatus
from uav_crowd_msgs.srv import RegisterUav, SubmitTask

from edge_orchestrator.conversions import OWNER_KINDS, metrics_from_msg, sign_status
from edge_orchestrator.core.credentials import make_throwaway_secret
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.orchestrator import Orchestrator
from edge_orchestrator.core.registry import OwnerKind, UavProfile as CoreProfile
from edge_orchestrator.core.task_pool import TERMINAL_STATES, TaskState
from edge_orchestrator.core.lockstep import lockstep_config
from sim_world.conversions import grid_map_to_msg, task_msg, tick_msg
from sim_world.core.actions import moves
from sim_world.core.config import ScenarioConfig
from sim_world.core.lockstep import Intent, WorldStepper
from sim_world.core.scenario import rng_for, sample_episode
from uav_agent.core.mission import StepFlags, UavMission
from orchestrator_rig import Rig, grid_map as _map, task as _task, world_tick as _tick

OWNER_CODE = {v: k for k, v in OWNER_KINDS.items()}


@pytest.fixture
def rig(make_rig):
    return lambda **params: make_rig(Rig, **params)


TWO = {"uav_0": (0, 1.0, 100.0, 0.8), "uav_1": (0, 1.0, 100.0, 0.8)}


def _tick0(r, order=(0, 1)):
    r.start(0, _map(), TWO, [_task(0, (5, 5))])
    r.tick_pub.publish(_tick(0, 0, [((0, 0), True, {}), ((1, 0), True, {})]))
    r.publish([r.status(f"uav_{i}", 0, (i, 0)) for i in order])
    return r.answer(0)


def test_assignment_per_tick_outcome_ends_episode_with_metrics(rig):
    r = rig()
    a0 = _tick0(r)
    assert not a0.episode_done and a0.withdrawals == []
    (a,) = a0.assignments
    assert a.task_id == "task0" and (a.goal.x, a.goal.y) == (5, 5) and not a.reassignment
    holder = int(a.uav_id[-1])
    cells = [(0, 0), (1, 0)]
    r.tick_pub.publish(_tick(0, 1, [(c, True, {}) for c in cells], steps=1))
    r.publish([r.status(f"uav_{i}", 1, cells[i], task_id="task0" if i == holder else "",
                        state=UavStatus.STATE_EN_ROUTE if i == holder else 0) for i in (0, 1)])
    a1 = r.answer(1)
    assert not a1.episode_done and a1.assignments == []
    cells[holder] = (5, 5)
    flags = [{"reached": i == holder} for i in (0, 1)]
    r.tick_pub.publish(_tick(0, 2, [(cells[i], True, flags[i]) for i in (0, 1)], steps=2))
    h = f"uav_{holder}"
    # the holder's outcome trio published first-outcome-last: the node orders by seq
    trio = [r.status(h, 2, (5, 5), task_id="task0", state=UavStatus.STATE_EN_ROUTE),
            r.outcome(h, 2, "task0"), r.status(h, 2, (5, 5))]
    r.publish([trio[2], trio[1]])
    other = 1 - holder
    r.publish([r.status(f"uav_{other}", 2, cells[other])])
    r.spin_until(r.ex, lambda: False, 0.05)
    assert not any(x.tick == 2 for x in r.got[AssignmentArray])   # still owed a status
    r.publish([trio[0]])
    a2 = r.answer(2)
    assert a2.episode_done and a2.assignments == []
    assert r.spin_until(r.ex, lambda: r.got[EpisodeMetrics] and r.got[PaymentArray], 5.0)
    (met,) = r.got[EpisodeMetrics]
    assert met.success == 1.0 and met.reach_steps == 2.0 and met.episode == 0 and met.seed == 7
    assert met.method == "proposed" and r.node.orch.pool.tasks["task0"].state is TaskState.COMPLETED
    assert r.node.counts["lost_status"] == 0 and r.node.counts["stale"] == 0


def test_arrival_order_does_not_change_the_result(rig):
    outs = []
    for order in ((0, 1), (1, 0)):
        r = rig()
        a = _tick0(r, order)
        outs.append([(x.uav_id, x.task_id) for x in a.assignments])
        outs[-1].append(r.node.orch.snapshot()["uavs"]["uav_0"][0].cell)
        r.close()
        r.close = lambda: None
    assert outs[0] == outs[1]


def test_silent_uav_dropped_after_deadline_and_task_redispatched_once(rig):
    r = rig(tick_timeout_s=0.1)
    holder = int(_tick0(r).assignments[0].uav_id[-1])
    other = 1 - holder
    t, answers = 1, []
    while t < 10:   # the holder goes silent while the world still has it in contact
        r.tick_pub.publish(_tick(0, t, [((i, 0), True, {}) for i in (0, 1)], steps=t))
        r.publish([r.status(f"uav_{other}", t, (other, 0))])
        answers.append(r.answer(t))
        if answers[-1].assignments:
            break
        t += 1
    withdrawn = [(w.tick, w.uav_id, w.task_id) for a in answers for w in a.withdrawals]
    assert withdrawn == [(t, f"uav_{holder}", "task0")]
    (again,) = answers[-1].assignments
    assert again.uav_id == f"uav_{other}" and again.task_id == "task0" and again.reassignment
    assert t == 4   # heard at tick 0, deadline 3 ticks: dropped at tick 4
    assert r.node.orch.monitor.is_dropped(f"uav_{holder}")
    assert r.node.counts["lost_status"] == t and r.node.counts["timeouts"] == t
    task = r.node.orch.pool.tasks["task0"]
    assert [h.uav for h in task.history if h.state is TaskState.ASSIGNED] == [f"uav_{holder}",
                                                                               f"uav_{other}"]


def test_stale_tick_and_episode_messages_rejected_and_counted(rig):
    r = rig()
    _tick0(r)
    snap = r.node.orch.snapshot()
    r.publish([r.status("uav_0", 0, (3, 3))])            # tick 0 is applied already
    assert r.spin_until(r.ex, lambda: r.node.counts["stale"] == 1, 5.0)
    r.tick_pub.publish(_tick(0, 0, [((0, 0), True, {}), ((1, 0), True, {})]))
    assert r.spin_until(r.ex, lambda: r.node.counts["stale"] == 2, 5.0)
    old = r.status("uav_1", 1, (3, 3))
    old.episode = 5                                      # a later episode, signed as such
    r.episode = 5
    r.publish([sign_status(old, r.parts["uav_1"])])
    r.episode = 0
    r.spin_until(r.ex, lambda: False, 0.1)
    assert r.node.orch.snapshot() == snap and len(r.got[AssignmentArray]) == 1
    assert r.node.episode == 0 and 5 in r.node.early.held   # held for episode 5's map
    r.map_pub.publish(_map(k=5))
    assert r.spin_until(r.ex, lambda: r.node.episode == 5, 5.0)
    assert r.node.counts["abandoned"] == 1
    r.publish([r.status("uav_0", 1, (0, 0))])            # episode 0 is over for the node
    assert r.spin_until(r.ex, lambda: r.node.counts["stale"] == 3, 5.0)


def test_requests_before_their_map_wait_for_it_without_shutting_the_node_out(rig):
    """A registration and a submission for episode 1 come before episode 1's map: the node
    still takes the map (and its timers run) while they wait, then answers both."""
    r = rig(tick_timeout_s=5.0)
    _tick0(r)
    cred = r.node.issue_credential("uav_0")
    reg = r.reg.call_async(RegisterUav.Request(episode=1, credential=cred.token, profile=UavProfile(
        uav_id="uav_0", owner_kind=0, payload_capacity_kg=1.0, energy_capacity=100.0, rep_prior=0.8)))
    sub = r.sub.call_async(SubmitTask.Request(episode=1, task=_task(0, (5, 5))))
    r.spin_until(r.ex, lambda: False, 0.3)   # both are in the node, awaiting episode 1
    assert not reg.done() and not sub.done()
    r.map_pub.publish(_map(k=1))
    assert r.spin_until(r.ex, lambda: reg.done() and sub.done(), 3.0), \
        "the waiting requests kept the map subscription from running"
    assert r.node.episode == 1
    assert reg.result().accepted, reg.result().message
    assert sub.result().accepted, sub.result().message


# ---- parity: the runner's protocol on the facade vs the same episode through the node ----------
SCENARIO = ScenarioConfig(grid_size=8, obstacle_density=0.05, n_uavs=3, n_tasks=2, t_max=25,
                          unreliable_ratio=0.5, unreliable_delivery_failure=0.5, p_drop=0.2)


def _scripted(cell, goal, action_set):
    """Greedy: the move that brings the UAV closest to its local goal."""
    d = np.asarray(cell) + moves(action_set) - np.asarray(goal)
    return int(np.argmin((d ** 2).sum(axis=1)))


def _play(spec, orch_side):
    """World + agents (WorldStepper, UavMission) around an orchestrator side; returns its
    (metrics, per-tick assignment log)."""
    cfg, stepper = spec.config, WorldStepper(spec)
    missions = [UavMission() for _ in range(spec.n_uavs)]
    payload = {f"task{t.task_id}": float(t.payload) for t in spec.tasks}
    log = []
    orch_side.begin(spec)
    for t in range(cfg.t_max + 1):
        views = stepper.views()
        reports = {}
        for i in stepper.expected():
            v, m, out = views[i], missions[i], []
            if m.flying:
                tid = m.task_id
                oc = m.after_step(StepFlags(v.reached, v.delivery_failed, v.collided, v.crashed,
                                            v.out_of_energy))
                if oc is not None:
                    out += [("status", v.cell, v.energy, tid, payload[tid], not m.grounded),
                            ("outcome", oc)]
            tid = m.task_id
            out.append(("status", v.cell, v.energy, tid, payload.get(tid, 0.0), not m.grounded))
            reports[i] = out
        done, assigns, withdrawals, metrics = orch_side.tick(t, stepper, reports)
        log.append((t, done, assigns, withdrawals))
        if done:
            return metrics, log
        for uid, _ in withdrawals:
            missions[int(uid[4:])].withdraw()
        fresh = set()
        for uid, tid, goal in assigns:
            missions[int(uid[4:])].assign(tid, goal)
            fresh.add(int(uid[4:]))
        intents = {}
        for i in stepper.expected():
            m, cell = missions[i], views[i].cell
            act = _scripted(cell, m.local_goal(cell), cfg.action_set) if m.flying else 0
            intents[i] = Intent(act, m.flying, i in fresh, m.goal or (0, 0))
        stepper.step(intents)
    raise AssertionError("episode did not end")


class DirectSide:
    """The facade driven the way uav_crowd_eval.runner._Episode drives it."""

    def __init__(self, redispatch_failed, seed, mode="crowd"):
        self.redispatch_failed, self.seed, self.mode = redispatch_failed, seed, mode

    def begin(self, spec):
        cfg = spec.config
        self.orch = Orchestrator(
            lockstep_config(cfg.grid_size, cfg.t_max, cfg.action_set, self.mode, True,
                            self.redispatch_failed),
            make_throwaway_secret(), rng_for(self.seed, spec.episode_index, "orchestrator"))
        self.parts, self.goals = {}, {}
        for i, u in enumerate(spec.uavs):
            cred = self.orch.issue_credential(f"uav_{i}", 0.0)
            self.orch.register(f"uav_{i}", CoreProfile(OwnerKind(u.owner_kind), u.payload_capacity,
                                                       u.energy_capacity, u.rep_prior),
                               cred.token, 0.0)
            self.parts[i] = Participant(cred)
        for task in spec.tasks:
            self.goals[f"task{task.task_id}"] = tuple(task.goal)
            self.orch.submit_task(f"task{task.task_id}", task.goal, task.urgency, task.payload,
                                  task.deadline, task.value, 0.0)
        self.holding = [None] * spec.n_uavs

    def _send(self, i, rep, t):
        if rep[0] == "status":
            _, cell, energy, tid, load, avail = rep
            self.orch.report_status(self.parts[i].status(cell, energy, load, task_id=tid,
                                                         available=avail), float(t))
        else:
            oc = rep[1]
            self.orch.report_outcome(self.parts[i].outcome(oc.task_id, oc.success, oc.collision),
                                     float(t))
            self.holding[i] = None

    def tick(self, t, stepper, reports):
        o = self.orch
        for i in sorted(reports):
            if len(reports[i]) == 3:
                self._send(i, reports[i][0], t)
                self._send(i, reports[i][1], t)
        end = t > 0 and all(x.state in TERMINAL_STATES for x in o.pool.tasks.values())
        for i in sorted(reports):
            self._send(i, reports[i][-1], t)
        if end or t >= stepper.t_max:
            return True, [], [], o.end_episode(float(t), *stepper.totals()).metrics
        o.check_deadlines(float(t))
        assigns = o.dispatch_round(float(t))
        withdrawals = []
        for i, tid in enumerate(self.holding):
            if tid is not None and o.registry.uavs[f"uav_{i}"].task_id != tid:
                withdrawals.append((f"uav_{i}", tid))
                self.holding[i] = None
        for a in assigns:
            self.holding[int(a.uav_id[4:])] = a.task_id
        return False, [(a.uav_id, a.task_id, self.goals[a.task_id]) for a in assigns], withdrawals, None


class NodeSide:
    """The same episode through the node: messages in a scrambled arrival order."""

    def __init__(self, rig):
        self.r = rig

    def begin(self, spec):
        cfg, k = spec.config, spec.episode_index
        grid = grid_map_to_msg(spec.grid, episode=k, t_max=cfg.t_max, action_set=cfg.action_set)
        profiles = {f"uav_{i}": (OWNER_CODE[OwnerKind(u.owner_kind)], u.payload_capacity,
                                 u.energy_capacity, u.rep_prior) for i, u in enumerate(spec.uavs)}
        self.r.start(k, grid, profiles, [task_msg(x) for x in spec.tasks])

    def tick(self, t, stepper, reports):
        r = self.r
        msgs = []
        for i in sorted(reports, reverse=True):
            uid, built = f"uav_{i}", []
            for rep in reports[i]:
                if rep[0] == "status":
                    _, cell, energy, tid, load, avail = rep
                    state = (UavStatus.STATE_EN_ROUTE if tid else
                             UavStatus.STATE_IDLE if avail else UavStatus.STATE_STOPPED)
                    built.append(r.status(uid, t, cell, energy, tid, state, load))
                else:
                    oc = rep[1]
                    built.append(r.outcome(uid, t, oc.task_id, oc.success, oc.collision))
            msgs += built[::-1]
        r.publish(msgs)
        r.tick_pub.publish(tick_msg(stepper, r.episode, r.probe.get_clock().now().to_msg()))
        a = r.answer(t)
        assigns = [(x.uav_id, x.task_id, (x.goal.x, x.goal.y)) for x in a.assignments]
        withdrawals = [(x.uav_id, x.task_id) for x in a.withdrawals]
        if not a.episode_done:
            return False, assigns, withdrawals, None
        assert r.spin_until(r.ex, lambda: any(m.episode == r.episode for m in r.got[EpisodeMetrics]), 5)
        met = [m for m in r.got[EpisodeMetrics] if m.episode == r.episode][-1]
        return True, assigns, withdrawals, metrics_from_msg(met)


# seed 6: a failed delivery re-dispatched; 7: holders drop out, tasks withdrawn, t_max reached
@pytest.mark.parametrize("seed,episodes,mode,redispatch", [
    (6, (0,), "crowd", True), (7, (0,), "crowd", True), (9, (0, 1), "crowd", True),
    (3, (0, 1), "centralized", False)])
def test_node_matches_the_runner_protocol_on_the_facade(rig, seed, episodes, mode, redispatch):
    r = rig(seed=seed, redispatch_failed=redispatch, tick_timeout_s=5.0, mode=mode)
    for k in episodes:
        spec = sample_episode(SCENARIO, seed, k)
        direct = _play(spec, DirectSide(redispatch, seed, mode))
        via_node = _play(spec, NodeSide(r))
        assert via_node[1] == direct[1]
        assert via_node[0] == direct[0]
    assert r.node.counts["lost_status"] == r.node.counts["lost_outcome"] == 0
    assert r.node.counts["stale"] == 0
