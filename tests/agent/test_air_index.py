"""AirIndex (issue 28): an agent's neighbours from one index of the tick, not a walk of the fleet;
the observation and the take-off rule it gives are those of the whole fleet's list."""
import collections

import numpy as np
import pytest

from sim_world.core.observation import ObservationSpec, observe_uav
from sim_world.core.scenario import sample_episode
from sim_world.core.scenario_io import default_scenario
from uav_agent import conversions as conv
from uav_agent.core.air_index import AirIndex
from uav_agent.core.takeoff import TakeoffRule


def _entries(cells, active, alive, energy=1.0):
    """WorldTick's UavObservation entries, as the node takes them."""
    from uav_crowd_msgs.msg import Cell, UavObservation

    return [UavObservation(uav_id=f"uav_{i}", cell=Cell(x=int(c[0]), y=int(c[1])), energy=energy,
                           alive=bool(al), active=bool(ac))
            for i, (c, ac, al) in enumerate(zip(cells, active, alive))]


def _fleet(rng, n, g):
    cells = rng.integers(0, g, size=(n, 2))
    cells[: n // 4] = cells[0]   # some UAVs share a cell (the world allows it today)
    return cells, rng.random(n) < 0.7, rng.random(n) < 0.9


@pytest.mark.parametrize("seed", range(20))
def test_near_is_the_fleets_list_within_reach(seed):
    rng = np.random.default_rng(seed)
    n, g = int(rng.integers(2, 120)), 16
    cells, active, alive = _fleet(rng, n, g)
    withdrawn = set(rng.choice(n, size=3).tolist())
    assigned = set(rng.choice(n, size=3).tolist())
    views = _entries(cells, active, alive)
    index = AirIndex(cells, active, alive, withdrawn, assigned)
    for me in range(n):
        everyone = conv.others_in_air(views, me, withdrawn, assigned)
        for reach in (0, 1, 3):
            x, y = conv.cell_of(views[me].cell)
            want = [c for c in everyone if max(abs(c[0] - x), abs(c[1] - y)) <= reach]
            assert collections.Counter(index.near(me, reach)) == collections.Counter(want)


def test_the_observation_and_take_off_from_the_index_equal_the_fleets():
    spec = sample_episode(default_scenario().replace(n_uavs=40), 1_000_000, 0)
    rng = np.random.default_rng(3)
    cells, active, alive = _fleet(rng, 40, spec.grid.size)
    views = _entries(cells, active, alive, 0.5)
    index = AirIndex(cells, active, alive)
    rule = TakeoffRule(0, 2)
    for obs_spec in (ObservationSpec("local", 3), ObservationSpec("local", 1)):
        reach = max(conv.observation_reach(obs_spec), rule.clearance)
        for me in range(40):
            near = index.near(me, reach)
            full = conv.observation(spec.grid, views, me, (0, 0), obs_spec)
            ours = conv.observation(spec.grid, views, me, (0, 0), obs_spec, others=near)
            np.testing.assert_array_equal(ours, full)
            here = conv.cell_of(views[me].cell)
            assert rule.cleared(me, 5, here, near) == rule.cleared(me, 5, here, conv.others_in_air(views, me))
    oracle = ObservationSpec("bfs_oracle")
    assert conv.observation_reach(oracle) == 1
    field = lambda g: np.zeros((spec.grid.size,) * 2)   # noqa: E731
    for me in range(40):
        np.testing.assert_array_equal(
            conv.observation(spec.grid, views, me, (0, 0), oracle, field, others=index.near(me, 1)),
            observe_uav(oracle, spec.grid, conv.cell_of(views[me].cell), (0, 0), 0.5, None,
                        conv.others_in_air(views, me), field))
