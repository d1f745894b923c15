# Sensing (docs/sensing.md): a wall across the workspace with one gap, unknown until sensed.
# From the start nothing is in sight (sensing radius 3); the straight plan towards the goal runs
# into the wall, and the robot has to find the gap (around y = 4.5) as it senses the wall.
name: sensing_wall_2d
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [0.00, -9.00], radius: 0.6}
  - {center: [0.00, -8.00], radius: 0.6}
  - {center: [0.00, -7.00], radius: 0.6}
  - {center: [0.00, -6.00], radius: 0.6}
  - {center: [0.00, -5.00], radius: 0.6}
  - {center: [0.00, -4.00], radius: 0.6}
  - {center: [0.00, -3.00], radius: 0.6}
  - {center: [0.00, -2.00], radius: 0.6}
  - {center: [0.00, -1.00], radius: 0.6}
  - {center: [0.00, 0.00], radius: 0.6}
  - {center: [0.00, 1.00], radius: 0.6}
  - {center: [0.00, 2.00], radius: 0.6}
  - {center: [0.00, 3.00], radius: 0.6}
  - {center: [0.00, 6.00], radius: 0.6}
  - {center: [0.00, 7.00], radius: 0.6}
  - {center: [0.00, 8.00], radius: 0.6}
  - {center: [0.00, 9.00], radius: 0.6}
start: [-7.0, 0.0]
goal: [7.0, 0.0]
goal_tolerance: 0.2
drift: {kind: zero}
diffusion: {kind: scalar, scale: 1.0}
# inclusion_margin 0.07 = 2.2 σ√h (h = 1 ms): every entry into a domain lies at least that far
# inside its outer sphere, where Drake's held noise resolves the law (docs/sensing.md, cause 2)
planner: {spacing: 1.0, inclusion_margin: 0.07}
controller: {variant: exact, M: 5.0}
sensing: {radius: 3.0}
seed: 0
