# A UAV's answer to a tick (docs/lockstep.md).
builtin_interfaces/Time stamp
uint32 episode
uint32 tick                 # the tick this action answers
string uav_id
uint8 action                # index into the action set A4 or A8 (sim_world.core.actions)
bool flying                 # holds a task: the world keeps it active
bool new_target             # took a new task this tick: the world sets its target
Cell target                 # the task goal
float64 target_radius       # cells
bool used_planner           # following a planner route (false: the policy alone)
Seal seal                   # signer, sequence, signature (Seal.msg)
