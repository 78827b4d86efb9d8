"""The paper's published numbers (Han & Kim 2026, Tables 5-8), transcribed as (mean, std).

Row keys are ours (see tables.py): Table 5 by method; Tables 6-8 "method@r=0.2" /
"method@p_drop=0.1". A metric the paper marks "–" (not applicable) is absent; Table 8 gives
Coll and ReachSteps without a std (std None). The paper prints no numbers for the ablation
of Section 5.8 (text only), so PAPER["ablation"] is empty.
"""
from __future__ import annotations

PPO, DQN, PROP = "centralized_ppo", "centralized_dqn", "proposed"

TABLE5 = {
    PPO: {"Success": (0.023, 0.089), "Utility": (1.580, 9.511), "Coll(event/step)": (0.000, 0.001),
          "ReachSteps": (200.0, 0.0), "EnergyLeft": (0.000, 0.000)},
    DQN: {"Success": (0.970, 0.095), "Utility": (73.580, 167.728), "Coll(event/step)": (0.022, 0.063),
          "ReachSteps": (30.6, 54.4), "EnergyLeft": (0.784, 0.270)},
    PROP: {"Success": (0.109, 0.174), "Utility": (145.315, 373.050), "Payment": (82.497, 16.893),
           "Gini": (0.201, 0.176), "Coll(event/step)": (0.029, 0.093), "ReachSteps": (200.0, 0.0),
           "EnergyLeft": (0.000, 0.000)},
}


def _sweep(param: str, rows: dict) -> dict:
    out = {}
    for level, (ppo, dqn, prop) in rows.items():
        out[f"{PPO}@{param}={level}"] = {"Success": ppo[0], "Utility": ppo[1]}
        out[f"{DQN}@{param}={level}"] = {"Success": dqn[0], "Utility": dqn[1]}
        out[f"{PROP}@{param}={level}"] = {"Success": prop[0], "Utility": prop[1], "Payment": prop[2],
                                          "Gini": prop[3]}
    return out


# Table 6: unreliable ratio r (PPO Succ, Util | DQN Succ, Util | Prop Succ, Util, Pay, Gini)
TABLE6 = _sweep("r", {
    "0.0": (((0.007, 0.001), (1.350, 0.725)), ((0.292, 0.003), (61.480, 5.590)),
            ((0.153, 0.077), (224.850, 193.466), (200.389, 39.282), (0.321, 0.009))),
    "0.2": (((0.007, 0.001), (1.462, 0.687)), ((0.292, 0.003), (59.140, 4.540)),
            ((0.118, 0.018), (242.454, 118.475), (205.294, 27.585), (0.312, 0.011))),
    "0.4": (((0.006, 0.000), (1.312, 0.288)), ((0.292, 0.001), (67.135, 5.030)),
            ((0.098, 0.019), (135.849, 36.163), (173.377, 15.545), (0.318, 0.006))),
})

# Table 7: dropout probability p_drop (baselines identical across levels in the paper)
TABLE7 = _sweep("p_drop", {
    "0.0": (((0.010, 0.000), (1.312, 0.288)), ((0.487, 0.002), (67.135, 5.030)),
            ((0.234, 0.039), (88.252, 70.438), (139.133, 38.546), (0.296, 0.005))),
    "0.1": (((0.010, 0.000), (1.312, 0.288)), ((0.487, 0.002), (67.135, 5.030)),
            ((0.122, 0.061), (80.935, 14.214), (111.729, 17.932), (0.296, 0.037))),
    "0.2": (((0.010, 0.000), (1.312, 0.288)), ((0.487, 0.002), (67.135, 5.030)),
            ((0.104, 0.040), (389.084, 258.813), (163.009, 18.216), (0.400, 0.021))),
})

# Table 8: Success, Utility (mean, std); Coll, ReachSteps as printed (no std)
TABLE8 = {}
for _lvl, _rows in {
    "0.0": {PPO: ((0.007, 0.001), (1.350, 0.725), 0.001), DQN: ((0.292, 0.003), (61.480, 5.590), 0.047),
            PROP: ((0.153, 0.077), (224.850, 193.466), 0.047)},
    "0.2": {PPO: ((0.007, 0.001), (1.462, 0.687), 0.001), DQN: ((0.292, 0.003), (59.140, 4.540), 0.047),
            PROP: ((0.118, 0.018), (242.454, 118.475), 0.047)},
    "0.4": {PPO: ((0.006, 0.001), (1.312, 0.288), 0.001), DQN: ((0.292, 0.001), (67.135, 5.030), 0.047),
            PROP: ((0.098, 0.019), (135.849, 36.163), 0.047)},
}.items():
    for _m, (_s, _u, _c) in _rows.items():
        TABLE8[f"{_m}@r={_lvl}"] = {"Success": _s, "Utility": _u, "Coll(event/step)": (_c, None),
                                    "ReachSteps": (200.0, None)}

PAPER = {"table5": TABLE5, "table6": TABLE6, "table7": TABLE7, "table8": TABLE8, "ablation": {}}


def paper_value(table: str, row: str, metric: str):
    """(mean, std or None), or None where the paper prints no value. A table flown as
    campaigns ("table6_campaign") is set beside the paper's table of the same number."""
    return PAPER.get(table.removesuffix("_campaign"), {}).get(row, {}).get(metric)
