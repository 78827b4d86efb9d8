"""A UAV agent node: one UAV of the lockstep system (docs/lockstep.md), flying its tasks
with a PPO or DQN policy along the planner's route.

The node is transport around uav_agent.core.agent_core.AgentEpisode, the agent core the
in-process runner drives too: it turns /world/map, /world/tick, /orchestrator/assignments, the
registration answer, route replies and timeouts into the core's events, and the core's signed
reports, route requests and intents into messages. What only a node has lives here: messages
that come early (a tick before its map or its registration answer, assignments before their
tick), one-shot timers on the steady clock (sim time only moves with the world; never a blocking
call in a callback), and futures of the service calls. The counters in `stats` say what went
wrong how often.
"""
from __future__ import annotations

import collections
import sys
from typing import Optional

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_crowd_msgs.msg import AssignmentArray, GridMap as GridMapMsg, TaskOutcome, UavAction, UavStatus, WorldTick
from uav_crowd_msgs.srv import PlanRoute, RegisterUav

from edge_orchestrator import conversions as orch_conv
from edge_orchestrator.core import enrolment
from edge_orchestrator.core.credentials import CredentialAuthority, load_secret
from edge_orchestrator.core.messages import Participant
from sim_world.conversions import grid_map_from_msg
from sim_world.core.distance import distance_field
from sim_world.core.campaign import EpisodeSource
from sim_world.core.scenario_io import resolve_scenarios
from uav_agent import conversions as conv, fleet_reader
from uav_agent.core.agent_core import STATS, AgentEpisode
from uav_agent.core.policy import fit_spec, load_policy, require_mode
from uav_agent.core.takeoff import TakeoffRule
from uav_agent.params import AGENT
from uav_crowd_common import names, qos
from uav_crowd_common.oneshots import OneShots
from uav_crowd_common.params import declare_all
from uav_crowd_common.runtime import run_nodes
from uav_crowd_common.secure_node import SecureNode
from uav_crowd_common.secure_service import sealed_replies

REGISTER_AGAIN_S = 2.0   # a registration unanswered this long is sent again


class AgentNode(Node):
    def __init__(self, node_name: str = "uav_0", fleet=None, **kwargs):
        super().__init__(node_name, **kwargs)
        v = declare_all(self, AGENT)
        self.uav_index, self.scenario_path, self.seed, self.n_uavs = (v[k] for k in ("uav_index", "scenario", "seed", "n_uavs"))
        self.policy_name, self.planner, self.lookahead = v["policy"], v["planner"], v["lookahead"]
        self.planner_budget_s, self.planner_timeout_s = v["planner_budget_s"], v["planner_timeout_s"]
        self.takeoff = TakeoffRule(v["takeoff_gap"], v["takeoff_clearance"])
        self.heartbeat_deadline_s = v["heartbeat_deadline_s"]
        self.tick_timeout_s, self.first_tick_timeout_s = v["tick_timeout_s"], v["first_tick_timeout_s"]
        self.add_post_set_parameters_callback(self._on_params_set)   # the two timeouts may change
        self.uav_id = names.agent_name(self.uav_index)
        if self.uav_id != self.get_name():
            raise ValueError(f"uav_index: {self.uav_index} names {self.uav_id!r}, but the node is {self.get_name()!r}")
        if self.uav_index >= self.n_uavs:
            raise ValueError(f"uav_index: must be in [0, {self.n_uavs - 1}] (n_uavs = {self.n_uavs}), got {self.uav_index}")
        self.scenarios = resolve_scenarios(self.scenario_path or None, n_uavs=self.n_uavs)
        self.source = EpisodeSource(self.scenarios, self.seed, v["campaign"])   # a campaign: its declared profile
        # a baseline (greedy_direction) is built for the scenario's action set; a checkpoint has its own
        self.policy = load_policy(self.policy_name, action_set=int(getattr(self.scenarios[0], "config",
                                                                           self.scenarios[0]).action_set))
        require_mode(self.policy, v["obs_mode"])
        for src in self.scenarios:   # the checkpoint's mode and R, or refused naming both
            self.obs_spec = fit_spec(self.policy, int(getattr(src, "config", src).action_set))
        self.secure = SecureNode(self, owned=(names.UAV_ACTION,))
        self.participant = (enrolment.TimedParticipant(enrolment.credential_from(self.secure.keystore))
                            if self.secure.enabled else
                            Participant(CredentialAuthority(load_secret()).issue(self.uav_id, 0.0)))
        self.stats = collections.Counter(dict.fromkeys(STATS, 0))
        self.last_obs: Optional[np.ndarray] = None
        self.ep: Optional[AgentEpisode] = None
        self._map_version = 0
        self._fields: dict = {}    # BFS distance fields of this episode's map, by goal
        self._early: list = []     # WorldTicks of an episode whose map has not come yet
        self._queue: list = []     # WorldTicks that came before the registration answer
        self._register_calls: list = []   # this episode's registration requests (futures)
        self._early_assignments: dict = {}   # tick -> AssignmentArray that came before its tick
        self._tick_msg = None      # the WorldTick being answered
        self._oneshots = OneShots(self, Clock(clock_type=ClockType.STEADY_TIME))
        self._plan_future = None   # (token, future) of the route request in flight
        self.pub_status = self.create_publisher(UavStatus, names.UAV_STATUS, qos.status(self.heartbeat_deadline_s),
                                                 event_callbacks=qos.QUIET_PUB)
        self.pub_outcome = self.create_publisher(TaskOutcome, names.UAV_OUTCOME, qos.LOCKSTEP, event_callbacks=qos.QUIET_PUB)
        self.pub_action = self.create_publisher(UavAction, names.UAV_ACTION, qos.LOCKSTEP, event_callbacks=qos.QUIET_PUB)
        self.create_subscription(GridMapMsg, names.WORLD_MAP, self._on_map, qos.MAP_IN)
        fleet_reader.subscribe(self, fleet)   # WorldTick, AssignmentArray: its own readers or its container's
        self.register_client = sealed_replies(self.secure, self.create_client(   # the orchestrator's reply only
            RegisterUav, names.SRV_REGISTER_UAV, qos_profile=qos.SERVICE), names.SRV_REGISTER_UAV)
        self.plan_client = self.create_client(PlanRoute, names.SRV_PLAN_ROUTE, qos_profile=qos.SERVICE)
        self.get_logger().info(f"UAV agent {self.uav_id}: {self.policy_name} policy, planner {self.planner}, "
                               f"scenario {self.scenario_path or 'paper default'}, seed {self.seed}")

    def _on_params_set(self, params) -> None:
        for prm in params:
            if prm.name in ("planner_timeout_s", "tick_timeout_s", "first_tick_timeout_s"):
                setattr(self, prm.name, float(prm.value))

    def _after(self, key: str, seconds: float, callback) -> None:
        self._oneshots.after(key, seconds, callback)

    def _cancel(self, *keys: str) -> None:
        for key in keys:
            self._oneshots.cancel(key)

    def _drain(self) -> None:
        """Log what the core noted, and drop a route request the core no longer waits for."""
        ep = self.ep
        for line in ep.warnings:
            self.get_logger().warning(line)
        ep.warnings.clear()
        if self._plan_future is not None and (ep.pending is None or ep.pending.token != self._plan_future[0]):
            _, future = self._plan_future
            self._plan_future = None
            self._cancel("plan", "plan_ready")
            if future is not None and not future.done():
                self.plan_client.remove_pending_request(future)

    # ------------------------------------------------------------ episodes
    def _on_map(self, msg: GridMapMsg) -> None:
        if not self.secure.admit(names.WORLD_MAP, msg):
            return
        k = int(msg.episode)
        if self.ep is not None and k == self.ep.k and int(msg.version) != self._map_version:
            self._map_version = int(msg.version)   # the map changed: its old routes are re-planned
            self.ep.on_map_version(self._map_version, grid_map_from_msg(msg).blocked())
        if self.ep is not None and k <= self.ep.k:
            return
        spec = self.source.episode(k)
        self._check_map(msg, spec)
        if self.ep is not None:
            self.ep.abandon_tick()
            self.ep.pending = None
            self._drain()
        self._cancel("assignments", "register", "register_poll")
        self._forget_registrations()
        planner = None if self.planner == "none" else self.planner
        self.ep = AgentEpisode(spec, self.uav_index, self.participant, self.lookahead, planner, self.stats,
                               map_version=int(msg.version), takeoff=self.takeoff)
        self._map_version, self._fields = int(msg.version), {}
        self._tick_msg, self._early_assignments = None, {}
        self._queue = [m for m in self._early if int(m.episode) == k]
        self._early = [m for m in self._early if int(m.episode) > k]
        self._register()

    def _check_map(self, msg: GridMapMsg, spec) -> None:
        why = conv.map_differs(msg, spec)
        if why:
            self.stats["map_mismatches"] += 1
            self.get_logger().error(f"episode {msg.episode}: {why}")

    def _register(self) -> None:
        """Register, giving up after first_tick_timeout_s. Secured, a request still unanswered
        after REGISTER_AGAIN_S goes out again (the orchestrator answers a repeated request
        alike): it may have gone to another server only, one that matched first and whose
        replies are refused. Unsecured, a second request would be a duplicate registration."""
        ep = self.ep
        again = lambda: self._register() if ep is self.ep and not ep.registered else None  # noqa: E731
        if "register" not in self._oneshots:
            self._after("register", self.first_tick_timeout_s, lambda: self._registered(ep, None))
        if not self.register_client.service_is_ready():
            self._after("register_poll", 0.02, again)
            return
        req = self.secure.seal(names.SRV_REGISTER_UAV, conv.register_request(
            ep.k, self.uav_id, ep.profile, self.participant.credential.token))
        future = self.register_client.call_async(req)
        self._register_calls.append(future)
        future.add_done_callback(lambda f: self._registered(ep, f))
        if self.secure.enabled:
            self._after("register_poll", REGISTER_AGAIN_S, again)

    def _forget_registrations(self) -> None:
        """Drop the registration requests still pending (those sent again, an old episode's)."""
        for call in self._register_calls:
            if not call.done():
                self.register_client.remove_pending_request(call)
        self._register_calls = []

    def _registered(self, ep: AgentEpisode, future) -> None:
        if ep is not self.ep or ep.registered:
            return
        self._cancel("register", "register_poll")
        res = future.result() if future is not None and future.done() else None
        accepted = res is not None and res.accepted
        why = res.message if res is not None else f"no answer within {self.first_tick_timeout_s} s"
        ep.registered_with(float(res.rep) if accepted else None, why)
        self._forget_registrations()
        self._drain()
        queued, self._queue = self._queue, []
        for msg in queued:
            self._on_tick(msg, checked=True)

    # ------------------------------------------------------------ ticks
    def _on_tick(self, msg: WorldTick, checked: bool = False) -> None:
        if not (checked or self.secure.admit(names.WORLD_TICK, msg)):
            return
        ep = self.ep
        if ep is None or int(msg.episode) > ep.k:
            self._early = self._early[-999:] + [msg]   # bounded: the map is normally just behind
            return
        if int(msg.episode) < ep.k or ep.silent or ep.done:
            return
        if not ep.registered:
            self._queue.append(msg)
            return
        t = int(msg.tick)
        if ep.tick is not None and t <= ep.tick.t:
            return
        self._cancel("assignments")
        if self.uav_index >= len(msg.uavs):
            self.get_logger().error(f"tick {t}: WorldTick holds {len(msg.uavs)} UAVs, not {self.uav_id}")
            return
        reports = ep.on_tick(t, conv.view_of(msg.uavs[self.uav_index]))
        self._drain()
        if ep.silent:
            self.get_logger().info(f"episode {ep.k} tick {t}: dropout, {self.uav_id} goes silent")
            return
        stamp = self._stamp()
        for r in reports:
            if r.kind == "outcome":
                self.pub_outcome.publish(orch_conv.outcome_msg(r.envelope, r.body, stamp))
            else:
                self.pub_status.publish(orch_conv.status_msg(r.envelope, r.body, ep.rep, stamp))
        self._tick_msg = msg
        early = self._early_assignments.pop(t, None)
        self._early_assignments = {k: v for k, v in self._early_assignments.items() if k > t}
        if early is not None:
            self._book(early, late=False)
        else:
            self._after("assignments", self.first_tick_timeout_s if t == 0 else self.tick_timeout_s,
                        self._assignments_timed_out)

    def _stamp(self):
        return self.get_clock().now().to_msg()

    def _on_assignments(self, msg: AssignmentArray, checked: bool = False) -> None:
        if not (checked or self.secure.admit(names.ORCH_ASSIGNMENTS, msg)):
            return
        ep = self.ep
        if ep is None or int(msg.episode) != ep.k or ep.silent or ep.done:
            return
        t, tick = int(msg.tick), ep.tick
        if tick is None or t > tick.t:
            self._early_assignments[t] = msg   # before its WorldTick
        elif t == tick.t and not tick.booked:
            self._cancel("assignments")
            self._book(msg, late=tick.answered)

    def _assignments_timed_out(self) -> None:
        ep = self.ep
        waited = self.first_tick_timeout_s if ep.tick is not None and ep.tick.t == 0 else self.tick_timeout_s
        go = ep.assignments_timed_out(waited)
        self._drain()
        if go:
            self._act()

    def _book(self, msg: AssignmentArray, late: bool) -> None:
        ep = self.ep
        request = ep.on_assignments(conv.assignments_of(msg.assignments), conv.assignments_of(msg.withdrawals),
                                    bool(msg.episode_done), late=late)
        self._drain()
        if request is not None:
            self._plan(request)
        elif not late and not ep.tick.answered:
            self._act()

    # ------------------------------------------------------------ planner
    def _plan(self, request) -> None:
        """Ask for a route; the action waits for it up to planner_timeout_s, the wait for the
        service to be matched (an agent may be up before its client has found the planner)
        included."""
        req = self.secure.seal(names.SRV_PLAN_ROUTE, conv.plan_request(
            request.map_version, request.start, request.goal, self.planner, self.planner_budget_s,
            request.seed))
        self._plan_future = (request.token, None)
        self._after("plan", self.planner_timeout_s, lambda: self._plan_timed_out(request.token))
        self._send_plan(request.token, req)

    def _send_plan(self, token: int, req) -> None:
        if self._plan_future is None or self._plan_future[0] != token:
            return
        if not self.plan_client.service_is_ready():
            self._after("plan_ready", 0.01, lambda: self._send_plan(token, req))
            return
        future = self.plan_client.call_async(req)
        self._plan_future = (token, future)
        self.stats["plans"] += 1
        future.add_done_callback(lambda f: self._planned(token, f, req))

    def _planned(self, token: int, future, req) -> None:
        if self._plan_future is None or self._plan_future[0] != token:
            return
        self._plan_future = None
        self._cancel("plan")
        res = None if future.cancelled() else future.result()
        if res is not None and not self.secure.admit_reply(names.SRV_PLAN_ROUTE, res, req):
            # a route the planner did not seal is never flown: the policy alone (a fallback)
            go = self.ep.route_failed(token, "reply refused (not sealed by the planner)")
        else:
            go = self.ep.on_route(token, None if res is None else conv.route_of(res),
                                  "request cancelled" if res is None else res.message)
        self._drain()
        if go:
            self._act()

    def _plan_timed_out(self, token: int) -> None:
        if self._plan_future is None or self._plan_future[0] != token:
            return
        asked = self._plan_future[1] is not None
        go = self.ep.route_failed(token, f"no route within {self.planner_timeout_s} s" if asked else
                                  f"{names.SRV_PLAN_ROUTE} is not available within {self.planner_timeout_s} s")
        self._drain()
        if go:
            self._act()

    # ------------------------------------------------------------ acting
    def _field(self, goal):
        if goal not in self._fields:
            self._fields[goal] = distance_field(~self.ep.spec.grid.blocked(), goal, self.ep.spec.config.action_set)
        return self._fields[goal]

    def _act(self) -> None:
        """Observation, the policy's action, UavAction of this tick."""
        ep, msg, tick = self.ep, self._tick_msg, self.ep.tick
        # the UAVs in the air near it: in its window, and in the take-off clearance on the ground
        others = conv.air_index(msg, tick.withdrawn, tick.assigned).near(
            self.uav_index, max(conv.observation_reach(self.obs_spec), self.takeoff.clearance))
        goal = ep.steer() if ep.airborne else ep.steer(others)
        action = 0
        if goal is not None:
            obs = conv.observation(ep.spec.grid, msg.uavs, self.uav_index, goal, self.obs_spec, self._field,
                                   others=others)
            self.last_obs = obs
            action = int(np.asarray(self.policy.act(obs[None]))[0])
        intent = ep.act(action)
        self.pub_action.publish(self.secure.seal(names.UAV_ACTION, conv.action_msg(
            self.uav_id, ep.k, ep.tick.t, intent, self._stamp())))

    def close(self) -> None:
        """On shutdown: what went wrong how often (the counters of `stats`)."""
        counts = ", ".join(f"{k} {v}" for k, v in self.stats.items() if v)
        print(f"{self.uav_id} stats: {counts or 'nothing counted'}", flush=True)


def main(args=None) -> None:
    sys.exit(run_nodes([AgentNode], args=args))
