# All dispatch decisions of one tick; possibly none (the lockstep protocol still needs the answer).
builtin_interfaces/Time stamp
uint32 episode
uint32 tick
TaskAssignment[] assignments
