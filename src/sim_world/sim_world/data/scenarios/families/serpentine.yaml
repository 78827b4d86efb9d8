# Map family "serpentine": parallel walls open at alternate ends: one long snake corridor.
# Every key left out takes its paper_default.yaml value. Format: docs/simulator.md.
kind: scenario
name: serpentine
map_family: serpentine
corridor_width: 1          # at most (G-1)//2
energy_budget: 250.0       # the snake is ~130 moves on 16x16: a 0.6-capacity UAV must make it
t_max: 300
