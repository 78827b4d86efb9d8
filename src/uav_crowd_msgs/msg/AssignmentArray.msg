# The orchestrator's answer to a tick: its dispatch decisions, possibly none.
builtin_interfaces/Time stamp
uint32 episode
uint32 tick
bool episode_done           # every task settled or t_max: the world ends the episode
TaskAssignment[] assignments
TaskAssignment[] withdrawals  # tasks taken back from a UAV (dropout, deadline)
Seal seal                   # signer, sequence, signature (Seal.msg)
