# Map family "uniform": the paper's map (Section 5.1), obstacle_density cells at random.
# Every key left out takes its paper_default.yaml value. Format: docs/simulator.md.
kind: scenario
name: uniform
map_family: uniform
obstacle_density: 0.15
