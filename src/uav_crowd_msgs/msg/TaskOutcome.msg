# How a task ended for the UAV that flew it (inputs of eqs. 2 and 3).
builtin_interfaces/Time stamp
uint32 episode
uint32 tick
string uav_id
string task_id
bool success
bool collision
bool dropout
bool handback               # handed back unfinished: the rest of the trip would eat the reserve
uint32 steps                # steps flown on this task
float64 energy_used         # normalized energy spent on this task, 0..1
float64 distance            # cells flown (d_i of eq. 2)
uint64 seq                  # strictly increasing per uav_id
string signature            # hex HMAC-SHA256, see edge_orchestrator.core.credentials
