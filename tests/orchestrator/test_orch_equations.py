"""Eqs. (1)-(6) and (11)-(14) against hand-computed numbers."""
import math

import numpy as np
import pytest

from edge_orchestrator.core import dispatch as dp
from edge_orchestrator.core import incentives as inc

P = inc.IncentiveParams()


def test_eq2_contribution_hand_computed():
    # d=16 -> phi_d=0.5, e=0.25 -> phi_e=0.25, u=0.8
    c = inc.contribution(16.0, 0.25, 0.8, True, False, False, P)
    assert c == pytest.approx(0.2 * 0.5 + 0.2 * 0.25 + 0.3 * 0.8 + 1.0)  # 1.39
    c = inc.contribution(16.0, 0.25, 0.8, False, True, True, P)
    assert c == pytest.approx(0.1 + 0.05 + 0.24 - 1.0 - 1.0)
    prox = inc.IncentiveParams(reward_distance=False)
    assert inc.phi_d(8.0, prox) == pytest.approx(0.75)
    assert inc.phi_d(100.0, P) == 1.0 and inc.phi_e(3.0, P) == 1.0


def test_eq3_reliability_update():
    assert inc.reliability_update(0.5, True, False, False, 0.2) == pytest.approx(0.6)
    assert inc.reliability_update(0.5, True, True, False, 0.2) == pytest.approx(0.4)
    assert inc.reliability_update(0.5, True, False, True, 0.2) == pytest.approx(0.4)
    assert inc.reliability_update(0.5, False, False, False, 1.0) == 0.0


def test_eq4_eq5_payment_and_total():
    r = inc.payment(1.39, 0.6, P)
    assert r == pytest.approx(1.0 + math.tanh(1.39) + 0.5 * 0.6)
    clip = inc.IncentiveParams(sigma="clip")
    assert inc.payment(1.39, 0.6, clip) == pytest.approx(1.0 + 1.0 + 0.3)
    assert inc.payment(-0.4, 0.0, clip) == pytest.approx(0.6)
    assert inc.total_payment([1.0, 2.5, 0.5]) == pytest.approx(4.0)


def test_eq6_gini_as_written():
    # pairs |1-3|=2 counted twice -> 4 ; 2|S| sum = 2*2*4 = 16
    assert inc.gini([1.0, 3.0], eps=0.0) == pytest.approx(0.25)
    assert inc.gini([2.0, 2.0, 2.0]) == pytest.approx(0.0)
    # [0,0,3]: sum|diff| = 4*3 = 12 ; 2*3*3 = 18
    assert inc.gini([0.0, 0.0, 3.0], eps=0.0) == pytest.approx(12 / 18)
    assert inc.gini([0.0, 0.0]) == 0.0  # eps keeps it defined


def test_eq1_utility():
    assert inc.platform_utility(10.0, 2.0, 30.0, 1.5, 0.1) == pytest.approx(10 - 3 - 3)


def test_eq13_feasibility():
    battery = np.array([0.5, 0.1, 0.5])
    cap = np.array([1.0, 1.0, 0.2])
    req = np.array([0.5, 0.0])
    zone = np.array([True, False])
    f = dp.feasibility_mask(battery, cap, req, zone, b_min=0.15)
    np.testing.assert_array_equal(f, [[True, False], [False, False], [False, False]])


def test_eta_and_eq11_hand_computed():
    cells = np.array([[0, 0]])
    goals = np.array([[3, 4], [0, 2]])
    d = dp.travel_distance(cells, goals, 8)
    assert d[0, 0] == pytest.approx(4 + (math.sqrt(2) - 1) * 3)
    assert dp.travel_distance(cells, goals, 4)[0, 0] == 7
    eta = dp.heuristic_eta(np.array([[2.0]]), np.array([0.55]), np.array([10.0]), 0.15)
    # usable 0.4, need 0.2 -> energy factor 0.5; distance factor 1/3
    assert eta[0, 0] == pytest.approx(0.5 / 3)
    assert dp.heuristic_eta(np.array([[5.0]]), np.array([0.55]), np.array([10.0]), 0.15)[0, 0] == 0
    params = dp.DispatchParams(alpha=1.0, beta=2.0, gamma=1.0, delta=0.5)
    a = dp.attractiveness(np.array([2.0]), np.array([[0.5]]), np.array([0.8]), np.array([0.25]),
                          np.array([[True]]), params)
    assert a[0, 0] == pytest.approx(2.0 * 0.25 * 0.8 * 0.5)
    assert dp.attractiveness(np.array([2.0]), np.array([[0.5]]), np.array([0.8]),
                             np.array([0.25]), np.array([[False]]), params)[0, 0] == 0.0


def test_eq12_probabilities():
    a = np.array([[1.0, 3.0, 0.0], [0.0, 0.0, 0.0]])
    p = dp.selection_probabilities(a)
    np.testing.assert_allclose(p, [[0.25, 0.75, 0.0], [0.0, 0.0, 0.0]])


def test_eq14_pheromone():
    params = dp.DispatchParams(rho_t=0.1, kappa_s=1.0, kappa_f=0.1)
    assert dp.pheromone_update(1.0, True, params) == pytest.approx(1.9)
    assert dp.pheromone_update(1.0, False, params) == pytest.approx(1.0)
    assert dp.pheromone_update(10.0, True, params) == 10.0  # tau_max cap
