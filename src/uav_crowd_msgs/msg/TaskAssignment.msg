# A dispatch decision (Algorithm 3): uav_id flies task_id. Route waypoints come from the planner.
builtin_interfaces/Time stamp
uint32 episode
uint32 tick
string uav_id
string task_id
Cell goal
float64 region_radius       # cells
float64 urgency             # u_j in (0, 1]
bool reassignment           # true when the task was re-dispatched after a failure or dropout
Cell[] waypoints            # optional route guidance, start to goal; empty: the UAV asks the planner
