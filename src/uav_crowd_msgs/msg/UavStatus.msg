# Periodic status and heartbeat of one UAV (also the application heartbeat of dropout detection).
uint8 STATE_IDLE=0          # available for dispatch
uint8 STATE_EN_ROUTE=1      # flying an assigned task
uint8 STATE_DONE=2          # finished its task, no longer flying
uint8 STATE_STOPPED=3       # out of energy or terminal collision
uint8 STATE_DROPPED=4       # left the episode (participation dropout)

builtin_interfaces/Time stamp
string uav_id
uint32 episode
uint32 tick                 # simulation step
Cell cell
float64 energy              # normalized remaining energy, 0..1
float64 payload_kg          # payload currently carried, >= 0
uint8 state                 # STATE_*
float64 rep                 # reliability as the UAV last heard it, 0..1
string task_id              # empty when none
uint64 seq                  # strictly increasing per uav_id (replay protection)
string signature            # hex HMAC-SHA256 of the report, see edge_orchestrator.core.credentials
