# Paper defaults (Han & Kim 2026, Section 5.1, Tables 1 and 4). Format: docs/simulator.md.
kind: scenario
name: paper_default
grid_size: 16              # G; sensitivity sweep uses 12 and 20
obstacle_density: 0.15     # 38 obstacles on 16x16, uniform random placement
obstacle_count: null       # set an integer to override the density
map_family: uniform        # uniform | maze | rooms | serpentine | u_trap (examples: families/)
corridor_width: 1          # maze, serpentine
room_size: 4               # rooms
door_width: 1              # rooms
n_traps: 3                 # u_trap
trap_size: 5               # u_trap
region_radius: 0.0         # disaster region = one goal cell; > 0 makes it a circle
n_uavs: 5
n_tasks: 3
start_mode: depot          # depot | random
depot: null                # null: a uniform free cell per episode
t_max: 200                 # timeout yields ReachSteps = T_max
action_set: 8              # 4 | 8
collision_mode: bounce     # bounce | terminal
energy_budget: 100.0       # move units (straight 1, diagonal sqrt 2) times the profile factor
restricted_zones: 0        # optional zones Z (off by default)
restricted_zone_size: 2
restricted_mode: hard      # hard | penalty
unreliable_ratio: 0.0      # r, swept over {0.0, 0.2, 0.4}
unreliable_action_noise: 0.3
unreliable_delivery_failure: 0.3
p_drop: 0.0                # swept over {0.0, 0.1, 0.2}
dropout_window: 30         # a dropout falls on a tick uniform in [1, 30): within the missions
profiles:
  individual: {weight: 0.5, payload_capacity: [1.0, 2.0], energy_capacity: [0.6, 1.0], rep_prior: [0.5, 0.9]}
  enterprise: {weight: 0.3, payload_capacity: [2.0, 5.0], energy_capacity: [0.9, 1.4], rep_prior: [0.7, 0.95]}
  public: {weight: 0.2, payload_capacity: [1.0, 4.0], energy_capacity: [1.0, 1.5], rep_prior: [0.8, 1.0]}
tasks:
  urgency: [0.1, 1.0]
  payload: [0.5, 3.0]
  deadline: [40, 200]
  value: [1.0, 10.0]
max_resamples: 1000
seed: 0
