# What an owner declares when enrolling a UAV (crowdsourcing layer, Section 3.1).
uint8 OWNER_INDIVIDUAL=0
uint8 OWNER_ENTERPRISE=1
uint8 OWNER_PUBLIC=2

string uav_id               # 1..64 chars, [A-Za-z0-9_-]
uint8 owner_kind            # OWNER_*
float64 payload_capacity_kg # >= 0
float64 energy_capacity     # energy budget in straight-move units (> 0); a diagonal move costs sqrt(2)
float64 rep_prior           # initial reliability rep_i, 0..1
