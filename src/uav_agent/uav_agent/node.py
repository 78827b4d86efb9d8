"""A UAV agent node: one UAV of the lockstep system (docs/lockstep.md), flying its tasks
with a PPO or DQN policy along the planner's route.

Per episode k (on /world/map naming k) it derives the episode itself (sample_episode: its
profile, dropout tick, the task payloads, its planner seed stream) and registers; ticks that
come before the answer wait in a queue. Per WorldTick t: silent for good from its dropout
tick on; else the step's outcome (status with the task, then the outcome), the tick status,
and on AssignmentArray t: withdrawals, its new task (a planner route for guided methods),
its observation (observe_one), the policy's action -> UavAction t. Every wait is a future
or a one-shot timer on the steady clock (sim time only moves with the world), never a
blocking call in a callback; the counters in `stats` say what went wrong how often.
"""
from __future__ import annotations

import math
import sys
from typing import Optional

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_crowd_msgs.msg import AssignmentArray, GridMap as GridMapMsg, TaskOutcome, UavAction, UavStatus, WorldTick
from uav_crowd_msgs.srv import PlanRoute, RegisterUav

from edge_orchestrator.conversions import sign_outcome, sign_status
from edge_orchestrator.core.credentials import CredentialAuthority, load_secret
from edge_orchestrator.core.messages import Participant
from sim_world.conversions import grid_map_from_msg
from sim_world.core.scenario import sample_episode
from sim_world.core.scenario_io import resolve_scenarios
from uav_agent import conversions as conv
from uav_agent.core.agent_state import EpisodeState, TickState
from uav_agent.core.policy import load_policy
from uav_agent.params import AGENT
from uav_crowd_common import names, qos
from uav_crowd_common.oneshots import OneShots
from uav_crowd_common.params import declare_all
from uav_crowd_common.runtime import run_nodes

STATS = ("registrations", "registration_failures", "ticks_answered", "outcomes", "plans",
         "planner_fallbacks", "assignment_timeouts", "late_assignments", "abandoned_ticks", "map_mismatches")


class AgentNode(Node):
    def __init__(self, node_name: str = "uav_0", **kwargs):
        super().__init__(node_name, **kwargs)
        v = declare_all(self, AGENT)
        self.uav_index = v["uav_index"]
        self.scenario_path = v["scenario"]
        self.seed = v["seed"]
        self.n_uavs = v["n_uavs"]
        self.policy_name = v["policy"]
        self.planner = v["planner"]
        self.lookahead = v["lookahead"]
        self.planner_budget_s = v["planner_budget_s"]
        self.planner_timeout_s = v["planner_timeout_s"]
        self.heartbeat_deadline_s = v["heartbeat_deadline_s"]
        self.tick_timeout_s = v["tick_timeout_s"]
        self.first_tick_timeout_s = v["first_tick_timeout_s"]
        self.add_post_set_parameters_callback(self._on_params_set)   # the two timeouts may change
        self.uav_id = f"{names.NODE_AGENT_PREFIX}{self.uav_index}"
        if self.uav_id != self.get_name():
            raise ValueError(f"uav_index: {self.uav_index} names {self.uav_id!r}, but the node is {self.get_name()!r}")
        if self.uav_index >= self.n_uavs:
            raise ValueError(f"uav_index: must be in [0, {self.n_uavs - 1}] (n_uavs = {self.n_uavs}), got {self.uav_index}")
        self.scenarios = resolve_scenarios(self.scenario_path or None, n_uavs=self.n_uavs)
        self.policy = load_policy(self.policy_name)
        for src in self.scenarios:
            action_set = int(getattr(src, "config", src).action_set)
            if action_set != int(self.policy.action_set):
                raise ValueError(f"policy: {self.policy_name} flies A{self.policy.action_set}, "
                                 f"the scenario's action set is A{action_set}")
        self.participant = Participant(CredentialAuthority(load_secret()).issue(self.uav_id, 0.0))
        self.stats = dict.fromkeys(STATS, 0)
        self.last_obs: Optional[np.ndarray] = None
        self.ep: Optional[EpisodeState] = None
        self.tick: Optional[TickState] = None
        self._early: list = []   # WorldTicks of an episode whose map has not come yet
        self._oneshots = OneShots(self, Clock(clock_type=ClockType.STEADY_TIME))
        self._plan_seq = 0
        self._plan_pending = None  # (token, future, task_id)
        self.pub_status = self.create_publisher(UavStatus, names.UAV_STATUS, qos.status(self.heartbeat_deadline_s),
                                                 event_callbacks=qos.QUIET_PUB)
        self.pub_outcome = self.create_publisher(TaskOutcome, names.UAV_OUTCOME, qos.LOCKSTEP, event_callbacks=qos.QUIET_PUB)
        self.pub_action = self.create_publisher(UavAction, names.UAV_ACTION, qos.LOCKSTEP, event_callbacks=qos.QUIET_PUB)
        self.create_subscription(GridMapMsg, names.WORLD_MAP, self._on_map, qos.MAP)
        self.create_subscription(WorldTick, names.WORLD_TICK, self._on_tick, qos.LOCKSTEP, event_callbacks=qos.QUIET_SUB)
        self.create_subscription(AssignmentArray, names.ORCH_ASSIGNMENTS, self._on_assignments, qos.LOCKSTEP,
                                 event_callbacks=qos.QUIET_SUB)
        self.register_client = self.create_client(RegisterUav, names.SRV_REGISTER_UAV, qos_profile=qos.SERVICE)
        self.plan_client = self.create_client(PlanRoute, names.SRV_PLAN_ROUTE, qos_profile=qos.SERVICE)
        self.get_logger().info(f"UAV agent {self.uav_id}: {self.policy_name} policy, planner {self.planner}, "
                               f"scenario {self.scenario_path or 'paper default'}, seed {self.seed}")

    def _on_params_set(self, params) -> None:
        for prm in params:
            if prm.name in ("planner_timeout_s", "tick_timeout_s", "first_tick_timeout_s"):
                setattr(self, prm.name, float(prm.value))

    # ------------------------------------------------------------ timers (steady clock)
    def _after(self, key: str, seconds: float, callback) -> None:
        self._oneshots.after(key, seconds, callback)

    def _cancel(self, key: str) -> None:
        self._oneshots.cancel(key)

    # ------------------------------------------------------------ episodes
    def _on_map(self, msg: GridMapMsg) -> None:
        k = int(msg.episode)
        if self.ep is not None and k <= self.ep.k:
            return
        spec = sample_episode(self.scenarios[k % len(self.scenarios)], self.seed, k)
        self._check_map(msg, spec)
        self._abandon_tick()
        self._cancel_plan()
        self._cancel("register")
        self._cancel("register_poll")
        self.ep = EpisodeState(spec, self.uav_index, self.lookahead, msg.version)
        self.ep.queue = [m for m in self._early if int(m.episode) == k]
        self._early = [m for m in self._early if int(m.episode) > k]
        self._register()

    def _check_map(self, msg: GridMapMsg, spec) -> None:
        try:
            grid = grid_map_from_msg(msg)
            same = (grid.size == spec.grid.size and np.array_equal(grid.blocked(), spec.grid.blocked())
                    and int(msg.t_max) == int(spec.config.t_max))
        except ValueError as err:
            same = False
            self.get_logger().error(f"episode {msg.episode}: bad map message: {err}")
        if not same:
            self.stats["map_mismatches"] += 1
            self.get_logger().error(f"episode {msg.episode}: the world's map differs from the one derived here "
                                    f"(scenario, seed and n_uavs must match the world's)")

    def _register(self) -> None:
        ep = self.ep
        if not self.register_client.service_is_ready():
            if "register" not in self._oneshots:  # give up after first_tick_timeout_s of polling
                self._after("register", self.first_tick_timeout_s, lambda: self._registered(ep, None))
            self._after("register_poll", 0.02, lambda: self._register() if ep is self.ep and not ep.registered else None)
            return
        self._cancel("register_poll")
        req = conv.register_request(ep.k, self.uav_id, ep.profile, self.participant.credential.token)
        future = self.register_client.call_async(req)
        self._after("register", self.first_tick_timeout_s, lambda: self._registered(ep, None, future))
        future.add_done_callback(lambda f: self._registered(ep, f))

    def _registered(self, ep: EpisodeState, future, stale=None) -> None:
        if ep is not self.ep or ep.registered:
            return
        self._cancel("register")
        self._cancel("register_poll")
        ep.registered = True
        res = future.result() if future is not None and future.done() else None
        if res is not None and res.accepted:
            self.stats["registrations"] += 1
            ep.rep = float(res.rep)
        else:
            self.stats["registration_failures"] += 1
            why = res.message if res is not None else f"no answer within {self.first_tick_timeout_s} s"
            self.get_logger().error(f"episode {ep.k}: registration of {self.uav_id} failed: {why}")
            if stale is not None:
                self.register_client.remove_pending_request(stale)
        queued, ep.queue = ep.queue, []
        for msg in queued:
            self._on_tick(msg)

    # ------------------------------------------------------------ ticks
    def _on_tick(self, msg: WorldTick) -> None:
        ep = self.ep
        if ep is None or int(msg.episode) > ep.k:
            self._early = self._early[-999:] + [msg]   # bounded: the map is normally just behind
            return
        if int(msg.episode) < ep.k or ep.silent or ep.done:
            return
        if not ep.registered:
            ep.queue.append(msg)
            return
        t = int(msg.tick)
        if self.tick is not None:
            if t <= self.tick.t:
                return
            self._abandon_tick()
        if t >= ep.dropout:
            ep.silent = True
            self._cancel_plan()
            self.get_logger().info(f"episode {ep.k} tick {t}: dropout, {self.uav_id} goes silent")
            return
        if self.uav_index >= len(msg.uavs):
            self.get_logger().error(f"tick {t}: WorldTick holds {len(msg.uavs)} UAVs, not {self.uav_id}")
            return
        me = msg.uavs[self.uav_index]
        cell, energy = conv.cell_of(me.cell), float(me.energy)
        if ep.task_start is not None and ep.flew:
            ep.task_start[1] += 1
            ep.task_start[2] += math.dist(cell, ep.last_cell)
        ep.last_cell = cell
        held = ep.mission.task_id
        outcome = ep.mission.after_step(conv.flags_of(me))
        if outcome is not None:
            self.stats["outcomes"] += 1
            self._status(t, cell, energy, self._payload(held), held)
            e0, n, d = ep.task_start or (energy, 0, 0.0)
            out = conv.outcome_msg(self.uav_id, ep.k, t, outcome, n, e0 - energy, d, self._stamp())
            self.pub_outcome.publish(sign_outcome(out, self.participant))
            ep.task_start = None
        self._status(t, cell, energy, self._payload(ep.mission.task_id), ep.mission.task_id)
        self.tick = TickState(msg)
        early = ep.assignments.pop(t, None)
        ep.assignments = {k: v for k, v in ep.assignments.items() if k > t}
        if early is not None:
            self._apply_assignments(early)
        else:
            self._after("assignments", self.first_tick_timeout_s if t == 0 else self.tick_timeout_s,
                        self._assignments_timed_out)

    def _payload(self, task_id) -> float:
        task = self.ep.tasks.get(task_id) if task_id else None
        return float(task.payload) if task is not None else 0.0

    def _status(self, t: int, cell, energy: float, payload: float, task_id) -> None:
        ep = self.ep
        msg = conv.status_msg(self.uav_id, ep.k, t, cell, energy, payload, task_id,
                              not ep.mission.grounded, ep.rep, self._stamp())
        self.pub_status.publish(sign_status(msg, self.participant))

    def _stamp(self):
        return self.get_clock().now().to_msg()

    def _on_assignments(self, msg: AssignmentArray) -> None:
        ep, tick = self.ep, self.tick
        if ep is None or int(msg.episode) != ep.k or ep.silent or ep.done:
            return
        t = int(msg.tick)
        if tick is None or t > tick.t:
            ep.assignments[t] = msg   # before its WorldTick
        elif t == tick.t and not tick.booked:
            if tick.answered:
                self._late(msg)
            else:
                self._cancel("assignments")
                self._apply_assignments(msg)

    def _assignments_timed_out(self) -> None:
        if self.tick is None or self.tick.booked or self.tick.answered:
            return
        self.stats["assignment_timeouts"] += 1
        waited = self.first_tick_timeout_s if self.tick.t == 0 else self.tick_timeout_s
        self.get_logger().warning(f"episode {self.ep.k} tick {self.tick.t}: no assignments within "
                                  f"{waited} s; acting on the current mission")
        self._act()

    def _late(self, msg: AssignmentArray) -> None:
        """Assignments for a tick already answered: booked, no route (the tick is gone); the
        next action tells the world the new target."""
        self.stats["late_assignments"] += 1
        self.tick.booked = True
        if msg.episode_done:
            self.ep.done = True
            return
        self._book(msg, plan=False)

    def _apply_assignments(self, msg: AssignmentArray) -> None:
        self.tick.booked = True
        if msg.episode_done:
            self.ep.done = True
            self.tick.answered = True
            self._cancel_plan()
            return
        self._book(msg, plan=True)
        if self.tick.plan_token is None:
            self._act()

    def _book(self, msg: AssignmentArray, plan: bool) -> None:
        """Withdrawals, then the new assignment (the runner's order)."""
        ep, tick, prefix = self.ep, self.tick, names.NODE_AGENT_PREFIX
        for w in msg.withdrawals:
            j = conv.uav_index(w.uav_id, prefix)
            if j is not None:
                tick.withdrawn.add(j)
            if w.uav_id == self.uav_id and ep.mission.task_id == w.task_id:
                ep.mission.withdraw()
                ep.task_start, ep.used_planner, ep.new_target = None, False, False
                self._cancel_plan()
        for a in msg.assignments:
            j = conv.uav_index(a.uav_id, prefix)
            if j is not None:
                tick.assigned.add(j)
            if a.uav_id != self.uav_id:
                continue
            task = ep.tasks.get(a.task_id)
            goal = task.goal if task is not None else conv.cell_of(a.goal)
            ep.mission.assign(a.task_id, goal, None)
            self._cancel_plan()
            ep.new_target, ep.used_planner = True, False
            me = tick.msg.uavs[self.uav_index]
            ep.task_start, ep.flew = [float(me.energy), 0, 0.0], False
            if self.planner != "none":
                seed = int(ep.plan_rng.integers(0, 2**31 - 1))   # one draw per plan, as the runner
                if plan:
                    self._plan(conv.cell_of(me.cell), goal, seed, a.task_id)
                else:
                    self._fallback(f"assignment of {a.task_id} came after the tick")

    # ------------------------------------------------------------ planner
    def _plan(self, start, goal, seed: int, task_id: str) -> None:
        """Ask for a route; the action waits for it up to planner_timeout_s, the wait for the
        service to be matched (an agent may be up before its client has found the planner)
        included."""
        self._plan_seq += 1
        token = self._plan_seq
        req = conv.plan_request(self.ep.map_version, start, goal, self.planner, self.planner_budget_s, seed)
        self._plan_pending = (token, None, task_id)
        self.tick.plan_token = token
        self._after("plan", self.planner_timeout_s, lambda: self._plan_timed_out(token))
        self._send_plan(token, req)

    def _send_plan(self, token: int, req) -> None:
        if self._plan_pending is None or self._plan_pending[0] != token:
            return
        if not self.plan_client.service_is_ready():
            self._after("plan_ready", 0.01, lambda: self._send_plan(token, req))
            return
        future = self.plan_client.call_async(req)
        self._plan_pending = (token, future, self._plan_pending[2])
        self.stats["plans"] += 1
        future.add_done_callback(lambda f: self._planned(token, f))

    def _planned(self, token: int, future) -> None:
        if self._plan_pending is None or self._plan_pending[0] != token:
            return  # too late: the UAV already flies on the policy alone
        _, _, task_id = self._plan_pending
        self._plan_pending = None
        self._cancel("plan")
        mission = self.ep.mission
        res = None if future.cancelled() else future.result()
        if mission.task_id == task_id:
            if res is None:
                route, ok = [mission.goal], False
            else:
                route, ok = conv.route_of(res, mission.goal)
            if not ok:
                why = res.message if res is not None else "request cancelled"
                self.get_logger().warning(f"{task_id}: no route ({why}); flying to the task goal")
            mission.assign(task_id, mission.goal, route)   # same task, no step yet: only the route
            self.ep.used_planner = ok
        self._resume(token)

    def _plan_timed_out(self, token: int) -> None:
        if self._plan_pending is None or self._plan_pending[0] != token:
            return
        asked = self._plan_pending[1] is not None
        self._cancel_plan()
        self._fallback(f"no route within {self.planner_timeout_s} s" if asked else
                       f"{names.SRV_PLAN_ROUTE} is not available within {self.planner_timeout_s} s")
        self._resume(token)

    def _fallback(self, why: str) -> None:
        self.stats["planner_fallbacks"] += 1
        self.get_logger().warning(f"{self.uav_id} {self.ep.mission.task_id}: {why}; flying on the policy alone")

    def _cancel_plan(self) -> None:
        pending, self._plan_pending = self._plan_pending, None
        self._cancel("plan")
        self._cancel("plan_ready")
        if pending is not None and pending[1] is not None and not pending[1].done():
            self.plan_client.remove_pending_request(pending[1])

    def _resume(self, token: int) -> None:
        if self.tick is not None and self.tick.plan_token == token:
            self.tick.plan_token = None
            self._act()

    # ------------------------------------------------------------ acting
    def _abandon_tick(self) -> None:
        """A newer tick (or episode) came while this one was unanswered: the world went on."""
        self._cancel("assignments")
        tick, self.tick = self.tick, None
        if tick is not None and not tick.answered:
            self.stats["abandoned_ticks"] += 1
            if tick.plan_token is not None:
                self._cancel_plan()
                self._fallback("the world moved on before the route came")

    def _act(self) -> None:
        """Observation, the policy's action, UavAction of this tick."""
        ep, tick = self.ep, self.tick
        tick.answered = True
        mission = ep.mission
        action = 0
        if mission.flying:
            me = tick.msg.uavs[self.uav_index]
            goal = mission.local_goal(conv.cell_of(me.cell))
            obs = conv.observation(ep.blocked, tick.msg.uavs, self.uav_index, goal, ep.field(goal),
                                   tick.withdrawn, tick.assigned)
            self.last_obs = obs
            action = int(np.asarray(self.policy.act(obs[None]))[0])
        new = ep.new_target and mission.flying
        msg = conv.action_msg(self.uav_id, ep.k, tick.t, action, mission.flying, new, mission.goal,
                              mission.flying and ep.used_planner, self._stamp())
        self.pub_action.publish(msg)
        ep.new_target = ep.new_target and not new
        ep.flew = mission.flying
        self.stats["ticks_answered"] += 1

    def close(self) -> None:
        """On shutdown: what went wrong how often (the counters of `stats`)."""
        counts = ", ".join(f"{k} {v}" for k, v in self.stats.items() if v)
        print(f"{self.uav_id} stats: {counts or 'nothing counted'}", flush=True)


def main(args=None) -> None:
    sys.exit(run_nodes([AgentNode], args=args))
