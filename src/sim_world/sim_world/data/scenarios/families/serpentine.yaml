# Map family "serpentine": parallel walls open at alternate ends: one long snake corridor.
# Every key left out takes its paper_default.yaml value. Format: docs/simulator.md.
kind: scenario
name: serpentine
map_family: serpentine
corridor_width: 1          # at most (G-1)//2
