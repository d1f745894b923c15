# Two rooms joined by a door, as an occupancy map (ROS map_server YAML over a PGM, 5 cm cells;
# ../data/maps/two_rooms.yaml): unknown cells count as occupied, the clearance never overstates
# (srhc_drake/world/occupancy.py). Point robot, b = 0, σ = 0.1 I.
name: two_rooms_map
n: 2
world: {map: ../data/maps/two_rooms.yaml}
start: [1.0, 1.0]
goal: [9.0, 3.5]
goal_tolerance: 0.1
drift: {kind: zero}
diffusion: {kind: scalar, scale: 0.1}
planner: {spacing: 0.6, eps_max: 0.1, R_max: 1.0}
controller: {variant: exact, M: 5.0, time_penalty: 50.0}  # σ = 0.1: without q the exact law takes ~R²/σ² = 100 s per domain
seed: 0
