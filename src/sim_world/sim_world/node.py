"""The world node: owns simulated time, the map and the episodes (docs/lockstep.md).

A thin layer over sim_world.core.lockstep.WorldStepper: it publishes /clock, the map and
each tick, submits the episode's tasks to the orchestrator, steps when every UAV in contact
has answered (or the tick deadline passed), records the graph to MCAP, and after K episodes
prints the metrics table and finishes.
"""
from __future__ import annotations

import sys
import time

from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock

from uav_crowd_msgs.msg import AssignmentArray, EpisodeMetrics, GridMap as GridMapMsg, UavAction, WorldTick
from uav_crowd_msgs.srv import SubmitTask

from edge_orchestrator.conversions import metrics_from_msg
from edge_orchestrator.core.metrics import format_table
from sim_world.conversions import grid_map_to_msg, task_msg, tick_msg
from sim_world.core.lockstep import Intent, WorldStepper
from sim_world.core.campaign import EpisodeSource
from sim_world.core.operations import arriving, energy_rule
from sim_world.core.scenario_io import resolve_scenarios
from sim_world.params import WORLD
from uav_crowd_common import names, qos
from uav_crowd_common.drain import create_drained_subscription
from uav_crowd_common.graph import REPORT_EVERY_S, missing_endpoints, missing_peers
from uav_crowd_common.params import declare_all
from uav_crowd_common.refusal_columns import fleet_totals, per_episode, with_refusals
from uav_crowd_common.runtime import run_nodes
from uav_crowd_common.secure_node import COUNTERS_SENT_WITHIN_S, RefusalBoard, SecureNode
from uav_crowd_common.secure_service import sealed_replies
from uav_crowd_common.security.policy import REFUSALS


SETTLE_S = 0.5  # after the world sees every endpoint, time for the peers to match each other


class WorldNode(Node):
    def __init__(self, node_name: str = names.NODE_WORLD, **kwargs):
        super().__init__(node_name, **kwargs)
        v = declare_all(self, WORLD)
        self.scenario_path = v["scenario"]
        self.seed = v["seed"]
        self.episodes = v["episodes"]
        self.first_episode = v["first_episode"]
        self.n_uavs = v["n_uavs"]
        self.method = v["method"]
        self.tick_timeout_s = v["tick_timeout_s"]
        self.first_tick_timeout_s = v["first_tick_timeout_s"]
        self.give_up_after = v["give_up_after_ticks"]
        self.tick_period_s = v["tick_period_s"]
        self.discovery_timeout_s = v["discovery_timeout_s"]
        self.exit_after_discovery = v["exit_after_discovery"]
        self.wait_for_planner = v["wait_for_planner"]
        self.record = v["record"]
        self.exit_code = 0
        self.scenarios = resolve_scenarios(self.scenario_path or None, n_uavs=self.n_uavs)
        self.source = EpisodeSource(self.scenarios, self.seed, v["campaign"])   # a campaign: one pool
        self._expected_peers = [names.NODE_ORCHESTRATOR] + [names.NODE_PLANNER] * self.wait_for_planner + [
            names.NODE_VIZ] * v["wait_for_viz"] + [
            names.agent_name(i) for i in range(self.n_uavs)]
        self.recorder = self._make_recorder() if self.record else None
        self.secure = SecureNode(self, owned=(names.WORLD_TICK, names.WORLD_MAP))
        self.refusals = RefusalBoard(self, self.secure)
        self.pub_clock = self.create_publisher(Clock, names.CLOCK, 10, event_callbacks=qos.QUIET_PUB)
        self.pub_map = self.create_publisher(GridMapMsg, names.WORLD_MAP, qos.MAP, event_callbacks=qos.QUIET_PUB)
        self.pub_tick = self.create_publisher(WorldTick, names.WORLD_TICK, qos.LOCKSTEP, event_callbacks=qos.QUIET_PUB)
        # The per-tick topics this node publishes or handles are recorded from its own endpoints:
        # a second subscription in this process would receive each of them again.
        self._record_clock = self._share(names.CLOCK, Clock, self.pub_clock.qos_profile)
        self._record_tick = self._share(names.WORLD_TICK, WorldTick, qos.LOCKSTEP)
        create_drained_subscription(self, UavAction, names.UAV_ACTION, self._taken(names.UAV_ACTION, UavAction, self._on_action),
                                    qos.LOCKSTEP_IN, with_info=True, raw=True, event_callbacks=qos.QUIET_SUB)
        self.create_subscription(AssignmentArray, names.ORCH_ASSIGNMENTS,
                                 self._taken(names.ORCH_ASSIGNMENTS, AssignmentArray, self._on_assignments),
                                 qos.LOCKSTEP_IN, raw=True, event_callbacks=qos.QUIET_SUB)
        self.create_subscription(EpisodeMetrics, names.ORCH_METRICS, self._on_metrics, qos.EPISODE_RESULTS_IN,
                                 event_callbacks=qos.QUIET_SUB)
        self.submit = sealed_replies(self.secure, self.create_client(   # the orchestrator's reply only
            SubmitTask, names.SRV_SUBMIT_TASK, qos_profile=qos.SERVICE), names.SRV_SUBMIT_TASK)
        self.metrics: list[EpisodeMetrics] = []
        self._refused = []   # fleet-wide refusal totals at each episode's metrics
        self.stepper = None
        self.episode = self.first_episode - 1
        self.global_tick = 0
        self._phase = "discovery"
        self._settled = None
        self._phase_since = time.monotonic()
        self._answers: dict[int, Intent] = {}
        self._assignments = None
        self._to_submit, self._submitting = [], None
        self.get_logger().info(
            f"world node: simulator of the crowdsourced multi-UAV grid world ({self.n_uavs} UAVs, "
            f"seed {self.seed}, {self.episodes} episodes, scenario {self.scenario_path or 'paper default'})")
        # Polled fast while discovering and submitting; while ticking it only times answers out,
        # and a 100 Hz wake-up there would cost more than the tick's own messages.
        self._watchdog = self.create_timer(0.01, self._on_watchdog)
        self._tick_watchdog = self.create_timer(min(max(self.tick_timeout_s / 20.0, 0.01), 0.1), self._on_watchdog)

    # ------------------------------------------------------------ phases
    def _enter(self, phase: str) -> None:
        self._phase, self._phase_since = phase, time.monotonic()
        self._first_tick_reported = 0.0
        if phase == "tick":
            self._watchdog.cancel()
        elif self._watchdog.is_canceled():
            self._watchdog.reset()

    def _waited(self) -> float:
        return time.monotonic() - self._phase_since

    def _on_watchdog(self) -> None:
        if self._phase == "discovery":
            self._discover()
        elif self._phase == "submitting":
            self._submit_next()
        elif self._phase == "tick" and self._waited() >= (
                self.first_tick_timeout_s if self.stepper.tick == 0 else self.tick_timeout_s):
            missing = [i for i in self._awaited() if i not in self._answers]
            self.get_logger().warning(
                f"episode {self.episode} tick {self.stepper.tick}: no answer from "
                f"{[names.agent_name(i) for i in missing] or 'none'}"
                f"{'' if self._assignments is not None else ' and no dispatch from the orchestrator'}")
            self._step()
        elif self._phase == "tick" and self.stepper.tick == 0:
            self._report_first_tick()
        elif self._phase == "closing" and self._waited() >= COUNTERS_SENT_WITHIN_S:
            self._finish(self.exit_code)
        elif self._phase == "metrics" and (len(self.metrics) > self._episodes_done
                                           or self._waited() >= self.tick_timeout_s * 5):
            if len(self.metrics) <= self._episodes_done:
                self.get_logger().error(f"no metrics for episode {self.episode} from the orchestrator")
                self.exit_code = 4
            self._next_episode()

    def _report_first_tick(self) -> None:
        """Tick 0 waits while the agents register: say so every REPORT_EVERY_S."""
        waited = self._waited()
        if waited < self._first_tick_reported + REPORT_EVERY_S:
            return
        self._first_tick_reported = waited
        awaited = self._awaited()
        self.get_logger().info(
            f"episode {self.episode} tick 0: waiting for the agents' first answers (they register "
            f"first): {sum(i in self._answers for i in awaited)} of {len(awaited)} in, "
            f"{'' if self._assignments is not None else 'no dispatch yet, '}"
            f"{waited:.0f} s of first_tick_timeout_s {self.first_tick_timeout_s:g}")

    def _discover(self) -> None:
        graph_check = self.exit_after_discovery or self.episodes == 0
        missing = missing_peers(self, self._expected_peers)
        if not missing and not graph_check:
            missing = missing_endpoints(self, self.n_uavs)
        if missing:
            self._settled = None
            if self._waited() >= self.discovery_timeout_s:
                self.get_logger().error(f"peers not discovered after {self.discovery_timeout_s} s: "
                                        f"{', '.join(missing)}")
                self._finish(3)
            return
        if self._settled is None:
            self._settled = time.monotonic() + (0.0 if graph_check else SETTLE_S)
        if time.monotonic() < self._settled:
            return
        self.get_logger().info(f"discovered all {len(self._expected_peers)} peers: "
                               f"{', '.join(self._expected_peers)}")
        if graph_check:
            return self._finish(0)
        if self.recorder is not None:
            self.recorder.discover()
        self._start_episode()

    # ------------------------------------------------------------ episodes
    @property
    def _episodes_done(self) -> int:
        return self.episode - self.first_episode

    def _start_episode(self) -> None:
        self.episode += 1
        spec = self.source.episode(self.episode)
        spec.grid.version = self.episode + 1
        self.stepper = WorldStepper(spec)
        self.secure.limits.learn(self.episode, spec.grid.size)   # the UAVs' targets lie in this map
        cfg = spec.config
        energy = energy_rule(spec)   # operations mode: where to recharge, and the reserve
        self.pub_map.publish(self.secure.seal(names.WORLD_MAP, grid_map_to_msg(
            spec.grid, episode=self.episode, t_max=cfg.t_max, action_set=cfg.action_set,
            **({} if energy is None else {"recharge_points": energy.points, "energy_reserve": energy.reserve}))))
        self._to_submit, self._submitting = arriving(spec, 0), None   # (operations: a stream)
        self._enter("submitting")

    def _submit_next(self) -> None:
        """Tasks go to the orchestrator one at a time, in order, as the runner submits them."""
        if self._submitting is not None and not self._submitting.done():
            if self._waited() < self.tick_timeout_s * 5:
                return
            self.get_logger().error(f"{names.SRV_SUBMIT_TASK}: no answer; the task is lost")
        elif self._submitting is not None and not self._submitting.result().accepted:
            self.get_logger().error(f"task refused: {self._submitting.result().message}")
        if not self._to_submit:
            return self._begin_tick()
        if not self.submit.service_is_ready():
            if self._waited() >= self.tick_timeout_s * 5:
                self.get_logger().error(f"{names.SRV_SUBMIT_TASK} is not available")
                self._to_submit = []
            return
        task = self._to_submit.pop(0)
        self._submitting = self.submit.call_async(self.secure.seal(
            names.SRV_SUBMIT_TASK, SubmitTask.Request(episode=self.episode, task=task_msg(task))))
        self._phase_since = time.monotonic()

    def _begin_tick(self) -> None:
        self._answers, self._assignments = {}, None
        st = self.stepper
        now = self.global_tick * self.tick_period_s
        self._publish(self.pub_clock, Clock(clock=_time_msg(now)), self._record_clock)
        tick = self.secure.seal(names.WORLD_TICK, tick_msg(st, self.episode, self.get_clock().now().to_msg()))
        self._publish(self.pub_tick, tick, self._record_tick)
        self._enter("tick")

    def _on_action(self, msg: UavAction) -> None:
        if not self.secure.admit(names.UAV_ACTION, msg):
            return
        st = self.stepper
        if self._phase != "tick" or msg.episode != self.episode or msg.tick != st.tick:
            return
        i = names.agent_index(msg.uav_id, st.n_uavs)
        if i is None or not st.in_contact(i):
            return
        if not 0 <= msg.action < st.world.action_set:
            self.get_logger().warning(f"{msg.uav_id}: action {msg.action} outside the action set")
            return
        self._answers[i] = Intent(int(msg.action), bool(msg.flying), bool(msg.new_target),
                                  (int(msg.target.x), int(msg.target.y)), float(msg.target_radius))
        self._maybe_step()

    def _on_assignments(self, msg: AssignmentArray) -> None:
        if not self.secure.admit(names.ORCH_ASSIGNMENTS, msg):
            return
        if self._phase != "tick" or msg.episode != self.episode or msg.tick != self.stepper.tick:
            return
        self._assignments = msg
        if msg.episode_done:
            self._end_episode()
        else:
            self._maybe_step()

    def _awaited(self) -> list[int]:
        return self.stepper.awaited(self.give_up_after)

    def _maybe_step(self) -> None:
        if self._assignments is not None and all(i in self._answers for i in self._awaited()):
            self._step()

    def _step(self) -> None:
        before = set(self._awaited())
        self.stepper.step(self._answers)
        for i in sorted(before - set(self._awaited())):
            self.get_logger().warning(
                f"episode {self.episode} tick {self.stepper.tick}: {names.agent_name(i)} silent "
                f"for {self.give_up_after} ticks: not waited for until it answers (its answers count as lost)")
        self.global_tick += 1
        self._to_submit, self._submitting = arriving(self.stepper.spec, self.stepper.tick), None
        if self._to_submit:   # operations mode: this tick's arrivals go in before WorldTick
            return self._enter("submitting")
        self._begin_tick()

    def _end_episode(self) -> None:
        self._enter("metrics")

    def _on_metrics(self, msg: EpisodeMetrics) -> None:
        if not self.secure.admit(names.ORCH_METRICS, msg):
            return
        if msg.episode == self.episode and len(self.metrics) == self._episodes_done:
            self.metrics.append(msg)
            self._refused.append(fleet_totals(self.refusals))

    def _next_episode(self) -> None:
        losses = self.stepper.comm_losses
        if losses:
            self.get_logger().warning(f"episode {self.episode}: {losses} answers lost")
        if self._episodes_done + 1 >= self.episodes:
            print(with_refusals(format_table([metrics_from_msg(m) for m in self.metrics]),
                                per_episode(self._refused)), flush=True)
            print(self.refusals.table(), flush=True)
            if self.recorder is not None:
                print(f"recording: {self.record}", flush=True)
            if self.recorder is not None and self.secure.enabled:   # every node's last counters recorded
                return self._enter("closing")
            return self._finish(self.exit_code)
        self._start_episode()

    # ------------------------------------------------------------ recording, shutdown
    def _share(self, topic: str, msg_type, qos_profile):
        if self.recorder is None:
            return None
        from sim_world.recording.recorder import message_type_name

        return self.recorder.share(topic, message_type_name(msg_type), [qos_profile])

    def _taken(self, topic: str, msg_type, handle):
        """A raw subscription's callback: record the message (if recording), then handle it."""
        record = self._share(topic, msg_type, qos.LOCKSTEP)

        def on_message(data: bytes, info) -> None:
            if record is not None:
                record(data, info)
            handle(deserialize_message(data, msg_type))
        return on_message

    @staticmethod
    def _publish(pub, msg, record) -> None:
        if record is None:
            return pub.publish(msg)
        data = serialize_message(msg)
        pub.publish(data)
        record(data, {})

    def _make_recorder(self):
        from sim_world.recording.recorder import GraphRecorder
        from sim_world.recording.writer import McapBagWriter

        return GraphRecorder(self, McapBagWriter(self.record))

    def close(self) -> None:
        if self.recorder is not None:
            if self.secure.enabled:   # its own last counters (its executor has stopped: no publish)
                self.recorder.write_last(REFUSALS, self.secure.counters())
            self.recorder.stop()
            self.recorder.writer.close()
            for line in self.recorder.report():
                print(line, flush=True)
            self.recorder = None

    def _finish(self, code: int) -> None:
        self.exit_code = code
        self._phase = "finished"
        self.context.try_shutdown()


def _time_msg(seconds: float):
    from builtin_interfaces.msg import Time

    sec = int(seconds)
    return Time(sec=sec, nanosec=int(round((seconds - sec) * 1e9)))


def main(args=None) -> None:
    sys.exit(run_nodes([WorldNode], args=args))
