# One UAV as the world sees it at a tick. The policy input itself is built by the agent
# (sim_world.core.observation.observe_one) from this, the map and its own local goal.
string uav_id
Cell cell
float64 energy              # normalized remaining energy, 0..1
bool in_contact             # false from its dropout tick on: the agent is silent for good
bool alive                  # not dropped, crashed or out of energy
bool active                 # in the air after this step: alive, flying, not arrived, no task ended
bool reached                # the step that ended at this tick reached its target
bool delivery_failed        # ... reached it but the delivery failed (unreliable UAV)
bool collided               # ... was a collision event
bool crashed                # ... was a terminal collision
bool out_of_energy          # ... emptied its battery
bool dropped                # ... was its dropout tick
