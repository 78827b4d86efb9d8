# The incentive outcome of one participant (Algorithm 1).
string uav_id
string task_id
float64 contribution        # C_i, eq. (2)
float64 payment             # R_i, eq. (4), >= 0
float64 rep                 # rep_i after the update of eq. (3), 0..1
