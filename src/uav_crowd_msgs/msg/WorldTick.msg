# The world's per-tick publication in the lockstep protocol (docs/lockstep.md).
builtin_interfaces/Time stamp
uint32 episode
uint32 tick
uint32 t_max
uint32 map_version
uint64 uav_steps            # UAV-steps flown so far this episode
uint32 collision_events     # collision events so far this episode
UavObservation[] uavs       # in UAV index order
Seal seal                   # signer, sequence, signature (Seal.msg)
