# A small fixed map (8x8): a wall with a gap, two UAVs at a depot corner, two tasks.
kind: fixed_map
name: fixed_example
grid_size: 8
obstacles: [[3, 0], [3, 1], [3, 2], [3, 3], [3, 4], [3, 6], [3, 7]]
restricted: [[5, 5], [5, 6]]
restricted_mode: penalty
region: {center: [6, 6], radius: 1.0}
starts: [[0, 0], [1, 0]]
tasks:
  - {goal: [6, 6], urgency: 0.9, payload: 1.0, deadline: 60, value: 5.0}
  - {goal: [7, 6], urgency: 0.4, payload: 2.0, deadline: 120, value: 3.0}
uavs:
  - {owner_kind: individual, payload_capacity: 2.0, energy_capacity: 60.0, rep_prior: 0.8}
  - {owner_kind: enterprise, payload_capacity: 4.0, energy_capacity: 90.0, rep_prior: 0.9}
config: {t_max: 100, action_set: 8, collision_mode: bounce, unreliable_ratio: 0.5, seed: 7}
