import math

import numpy as np
import pytest

from planner_node.core.cost import (CostGrid, CostWeights, near_obstacle_mask, route_cost,
                                    step_cost, validate_path)
from planner_testmaps import empty_map, random_case

W = CostWeights(lambda_l=1.0, lambda_o=0.5, lambda_z=5.0, lambda_e=0.2)


def test_components_on_hand_made_path():
    # obstacle at (2, 2); restricted (penalty) at (1, 0)
    gm = empty_map(5, obstacles=[(2, 2)], restricted=[(1, 0)], mode="penalty")
    path = [(0, 0), (1, 0), (2, 1), (3, 1), (4, 1)]
    rc = route_cost(path, gm, W, 8)
    assert rc.L == 4
    # entered cells: (1,0) zone, not near; (2,1) near; (3,1) near; (4,1) not near
    assert rc.N_near == 2
    assert rc.N_Z == 1
    assert rc.E == pytest.approx(3 + math.sqrt(2))
    expect = 1.0 * 4 + 0.5 * 2 + 5.0 * 1 + 0.2 * (3 + math.sqrt(2))
    assert rc.J == pytest.approx(expect, abs=1e-12)


def test_start_cell_is_not_charged_and_single_cell_path_costs_zero():
    gm = empty_map(4, obstacles=[(1, 1)])
    rc = route_cost([(0, 0)], gm, W, 8)
    assert (rc.J, rc.L, rc.N_near, rc.N_Z, rc.E) == (0.0, 0, 0, 0, 0.0)
    rc = route_cost([(0, 0), (0, 1)], gm, W, 4)  # (0,0) is near, (0,1) is near
    assert rc.N_near == 1


def test_near_mask_is_8_adjacency_without_obstacles():
    obs = np.zeros((5, 5), dtype=bool)
    obs[2, 2] = True
    near = near_obstacle_mask(obs)
    assert near.sum() == 8 and not near[2, 2] and near[1, 1] and near[3, 3] and not near[0, 0]


def test_hard_zone_entry_is_invalid():
    gm = empty_map(4, restricted=[(1, 0)], mode="hard")
    with pytest.raises(ValueError, match="hard restricted"):
        route_cost([(0, 0), (1, 0)], gm, W, 8)
    ok, why = validate_path([(0, 0), (1, 0), (2, 0)], gm, (0, 0), (2, 0), 8)
    assert not ok and "hard restricted" in why


@pytest.mark.parametrize("seed", range(5))
def test_step_costs_sum_to_J_exactly(seed):
    gm, s, g = random_case(10, seed, restricted=lambda r, n: r.random((n, n)) < 0.1, mode="penalty")
    from planner_node.core.plan import plan_route
    res = plan_route(gm, s, g, "ASTAR", weights=W)
    steps = [step_cost(u, v, gm, W, 8) for u, v in zip(res.path, res.path[1:])]
    total = 0.0
    for c in steps:
        total += c
    assert total == res.cost.J
    rc = res.cost
    assert rc.J == pytest.approx(W.lambda_l * rc.L + W.lambda_o * rc.N_near
                                 + W.lambda_z * rc.N_Z + W.lambda_e * rc.E, abs=1e-9)
    cg = CostGrid(gm, W, 8)
    assert cg.path_cost_flat([cg.flat(c) for c in res.path]) == pytest.approx(rc.J, abs=1e-12)


def test_validate_path_reasons():
    gm = empty_map(4, obstacles=[(1, 1)])
    assert validate_path([(0, 0), (1, 0), (2, 0)], gm, (0, 0), (2, 0), 4) == (True, "ok")
    assert "not a move" in validate_path([(0, 0), (2, 0)], gm, (0, 0), (2, 0), 8)[1]
    assert "not a move of A4" in validate_path([(0, 1), (1, 2)], gm, (0, 1), (1, 2), 4)[1]
    assert "obstacle" in validate_path([(0, 0), (1, 1), (2, 2)], gm, (0, 0), (2, 2), 8)[1]
    assert "starts at" in validate_path([(0, 1), (0, 2)], gm, (0, 0), (0, 2), 8)[1]
    assert "ends at" in validate_path([(0, 0), (0, 1)], gm, (0, 0), (0, 2), 8)[1]
    assert "off the grid" in validate_path([(0, 0), (-1, 0)], gm, (0, 0), (-1, 0), 8)[1]
    assert validate_path([], gm, (0, 0), (0, 0), 8)[0] is False


def test_weights_reject_bad_values():
    with pytest.raises(ValueError, match="lambda_o"):
        CostWeights(lambda_o=-1.0)
    with pytest.raises(ValueError, match="lambda_l"):
        CostWeights(lambda_l=float("nan"))
    with pytest.raises(ValueError, match="lambda_l \\+ lambda_e"):
        CostWeights(lambda_l=0.0, lambda_e=0.0)
