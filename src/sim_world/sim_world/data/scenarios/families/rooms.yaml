# Map family "rooms": square rooms, one-cell walls, a door in every wall two rooms share.
# Every key left out takes its paper_default.yaml value. Format: docs/simulator.md.
kind: scenario
name: rooms
map_family: rooms
room_size: 4               # cells a side (the last room takes the leftover cells)
door_width: 1              # <= room_size
