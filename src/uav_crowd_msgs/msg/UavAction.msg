# A UAV's action for a tick (index into the action set A4 or A8, see sim_world.core.actions).
builtin_interfaces/Time stamp
uint32 episode
uint32 tick                 # the tick this action answers
string uav_id
uint8 action                # 0..action_set-1
bool used_planner           # following a planner route (false: policy alone)
