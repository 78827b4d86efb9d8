# The static map of one episode. Published once per episode, transient-local and reliable.
uint8 ZONE_HARD=0           # restricted cells may not be entered
uint8 ZONE_PENALTY=1        # restricted cells cost extra in the route cost (eq. 7)

builtin_interfaces/Time stamp
uint32 episode
uint32 version              # changes with every new map; plans name the version they were made for
uint32 size                 # G: the grid is G x G cells
Cell[] obstacles
Cell[] restricted
uint8 restricted_mode       # ZONE_*
Cell region_center          # disaster region: cells within region_radius of region_center
float64 region_radius       # cells, >= 0 (0: a single goal cell)
uint32 t_max                # episode horizon in steps
uint8 action_set            # 4 or 8
Cell[] recharge_points      # operations mode: where UAVs recharge, the depot first; else empty
float64 energy_reserve      # operations mode: the battery reserve b_min (Eq. 13, issue 29)
Seal seal                   # signer, sequence, signature (Seal.msg)
