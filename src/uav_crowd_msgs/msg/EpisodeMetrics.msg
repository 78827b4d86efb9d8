# Per-episode metrics with the paper's CSV names (Table 3). NaN where not applicable
# (payment and Gini of the centralized baselines).
builtin_interfaces/Time stamp
uint32 episode
uint64 seed
string method               # e.g. proposed, centralized_ppo, centralized_dqn
float64 success             # Success: delivered tasks / tasks, 0..1
float64 utility             # Utility U, eq. (1)
float64 payment             # Payment P, eq. (5)
float64 gini                # Gini G, eq. (6)
float64 coll_per_step       # Coll(event/step): collision events per UAV-step flown
float64 reach_steps         # ReachSteps: mean delivery step, t_max when not delivered
float64 energy_left         # EnergyLeft: mean normalized energy left of UAVs that flew, 0..1
float64 v_task              # V_task of eq. (1)
float64 c_col               # C_col of eq. (1): collision events
uint32 rejected_inputs      # inputs the orchestrator rejected in this episode
Seal seal                   # signer, sequence, signature (Seal.msg)
