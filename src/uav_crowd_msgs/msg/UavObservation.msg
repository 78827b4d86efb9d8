# What one UAV observes at a tick. `features` is the policy input vector of
# sim_world.core.observation (its docstring lists every field).
string uav_id
Cell cell
float64 energy              # normalized, 0..1
bool active                 # false once done, stopped or dropped
bool reached                # reached its current target this tick
bool collided               # collision event this tick
float32[] features
