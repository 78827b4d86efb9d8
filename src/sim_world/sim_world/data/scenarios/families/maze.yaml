# Map family "maze": a perfect maze (one path between any two cells), corridors 1 or 2 wide.
# Every key left out takes its paper_default.yaml value. Format: docs/simulator.md.
kind: scenario
name: maze
map_family: maze
corridor_width: 1          # 1 or 2 on 16x16 (at most (G+1)//2 - 1)
