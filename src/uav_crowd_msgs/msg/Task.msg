# One emergency delivery request in the task pool.
uint8 TASK_QUEUED=0
uint8 TASK_ASSIGNED=1
uint8 TASK_IN_PROGRESS=2
uint8 TASK_COMPLETED=3
uint8 TASK_FAILED=4
uint8 TASK_REASSIGNED=5
uint8 TASK_EXPIRED=6

string task_id              # 1..64 chars
Cell goal                   # delivery cell (inside the disaster region)
float64 region_radius       # cells; the task is reached within this distance of goal
float64 urgency             # u_j in (0, 1]
float64 payload_required_kg # >= 0
uint32 deadline_tick        # the task expires if not delivered by this step
float64 value               # mission value of delivering it (V_task units)
uint8 state                 # TASK_*
string assigned_uav         # empty when none
