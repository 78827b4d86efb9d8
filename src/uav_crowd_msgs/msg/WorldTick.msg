# The world's per-tick publication in the lockstep protocol: everything the UAVs observe at `tick`.
builtin_interfaces/Time stamp
uint32 episode
uint32 tick
uint32 map_version
bool episode_done
UavObservation[] uavs
