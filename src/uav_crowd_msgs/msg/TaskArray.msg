# The task pool as the orchestrator sees it at one tick.
builtin_interfaces/Time stamp
uint32 episode
uint32 tick
Task[] tasks
Seal seal                   # signer, sequence, signature (Seal.msg)
