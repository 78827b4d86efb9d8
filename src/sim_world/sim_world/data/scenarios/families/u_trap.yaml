# Map family "u_trap": concave U-shaped walls on an open grid, each open on a random side.
# Every key left out takes its paper_default.yaml value. Format: docs/simulator.md.
kind: scenario
name: u_trap
map_family: u_trap
n_traps: 3
trap_size: 5               # side of each U, in [3, G]
