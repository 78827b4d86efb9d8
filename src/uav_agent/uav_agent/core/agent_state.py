"""What a UAV agent node keeps per episode and per tick it is answering (no rclpy)."""
from __future__ import annotations

from sim_world.core.distance import distance_field
from uav_agent.core.mission import UavMission
from uav_crowd_common.seeding import rng_for


class EpisodeState:
    """What the agent knows of episode k."""

    def __init__(self, spec, index: int, lookahead: int, map_version: int):
        self.spec, self.k, self.map_version = spec, int(spec.episode_index), int(map_version)
        self.dropout = int(spec.dropout_tick[index])
        self.profile = spec.uavs[index]
        self.tasks = {f"task{t.task_id}": t for t in spec.tasks}
        self.blocked = spec.grid.blocked()
        self.passable = ~self.blocked
        self.mission = UavMission(lookahead)
        self.plan_rng = rng_for(spec.seed, spec.episode_index, "planner", index)
        self.fields: dict = {}
        self.registered = False     # answer received (or given up on): ticks may be answered
        self.queue: list = []       # WorldTicks that came before that
        self.assignments: dict = {}  # tick -> AssignmentArray that came early
        self.rep = float(self.profile.rep_prior)
        self.silent = self.done = False
        self.task_start = None      # [energy at the start, steps flown, cells flown] of the task
        self.last_cell = None
        self.flew = False           # the last action flew (a step on the task was taken)
        self.new_target = False     # a task taken whose target the world has not been told yet
        self.used_planner = False   # the current task follows a planner route

    def field(self, goal):
        if goal not in self.fields:
            self.fields[goal] = distance_field(self.passable, goal, self.spec.config.action_set)
        return self.fields[goal]


class TickState:
    """One tick being answered: its WorldTick and what is still awaited."""

    def __init__(self, msg):
        self.msg, self.t = msg, int(msg.tick)
        self.withdrawn: set = set()
        self.assigned: set = set()
        self.booked = False      # its AssignmentArray applied
        self.answered = False    # its UavAction published (or given up on)
        self.plan_token = None   # the pending plan this tick's action waits for
