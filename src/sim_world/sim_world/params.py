"""The ROS parameters of the world and viz nodes (each node declares from its table; --help
and docs/parameters.md print them)."""
from __future__ import annotations

from uav_crowd_common.names import MAX_UAVS
from uav_crowd_common.params import NodeParams, Param

WORLD = NodeParams("sim_world", "world_node", "Owns simulated time, the map and the episodes: "
                   "publishes /clock, the map and each tick, records to MCAP, prints the metrics "
                   "table after the last episode.", (
    Param("scenario", "", "scenario file or folder; empty: the embedded paper default", read_only=True),
    Param("seed", 0, "base seed of every random draw", low=0, high=2**31 - 1, read_only=True),
    Param("episodes", 1, "episodes to run before the node finishes; 0: a discovery check only", low=0, high=1_000_000, read_only=True),
    Param("first_episode", 0, "index of the first episode", low=0, high=2**31 - 1, read_only=True),
    Param("campaign", "", "a campaign (issue 13): JSON object of its pool options ('{}': defaults; sim_world.core.campaign.campaign_options), one pool flies every episode; empty: none", read_only=True),
    Param("n_uavs", 5, "UAV agents taking part (overrides the scenario's n_uavs)", low=1, high=MAX_UAVS, read_only=True),
    Param("method", "proposed", "method name written into the metrics", read_only=True),
    Param("tick_timeout_s", 2.0, "wall-clock wait for a tick's answers before they count as lost", low=0.001, high=60.0),
    Param("first_tick_timeout_s", 10.0, "the same wait for an episode's tick 0, while the agents register", low=0.001, high=600.0),
    Param("give_up_after_ticks", 3, "stop waiting for an agent that missed this many ticks in a row (a crash) until it answers again; 0: always wait", low=0, high=1_000_000),
    Param("tick_period_s", 0.1, "simulated seconds per tick (/clock)", low=1e-6, high=3600.0, read_only=True),
    Param("discovery_timeout_s", 20.0, "time allowed for every peer (orchestrator, planner, each agent) to appear in the graph; raise it when the peers start elsewhere, later", low=0.1, high=600.0),
    Param("exit_after_discovery", False, "finish once every peer is discovered (a graph check)"),
    Param("wait_for_planner", True, "discovery waits for the planner too; false: start without it (agents fly on the policy alone)", read_only=True),
    Param("wait_for_viz", False, "discovery waits for the viz node too (the launcher sets it when it starts one), so the views have the run from tick 0; the lockstep never waits for it", read_only=True),
    Param("record", "", "MCAP file to record every topic to (must not exist yet); empty: no recording", read_only=True),
))

VIZ = NodeParams("sim_world", "viz", "An observer: the run in standard ROS types (nav_msgs/OccupancyGrid, "
                 "visualization_msgs/MarkerArray, nav_msgs/Path) for Foxglove and RViz, and optionally "
                 "a live Foxglove WebSocket server for every topic.", (
    Param("scenario", "", "the run's scenario file or folder (owner kinds); empty: the embedded default", read_only=True),
    Param("seed", 0, "the run's base seed (owner kinds)", low=0, high=2**31 - 1, read_only=True),
    Param("n_uavs", 5, "the run's UAV count (owner kinds)", low=1, high=MAX_UAVS, read_only=True),
    Param("campaign", "", "the run's campaign pool options, as the world's (owner kinds)", read_only=True),
    Param("live", "", "[HOST:]PORT of a Foxglove WebSocket server for every topic (host 127.0.0.1 if omitted); empty: none", read_only=True),
    # lowered once the first tick came, not before: starved while starting up, the node could
    # miss the first ticks (the world does not wait for an observer); off by default: a niced
    # node lags, and views it has not published when the world closes its recording are lost
    Param("niceness", 0, "added to the process's nice value once the run ticks (the lockstep nodes get the CPU first); 0: unchanged", low=0, high=19, read_only=True),
))
