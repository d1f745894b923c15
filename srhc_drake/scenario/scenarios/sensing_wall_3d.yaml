# Sensing (docs/sensing.md), 3-D: a disc-shaped wall of spheres across the straight line from the
# start to the goal, unknown until sensed (radius 3): the first plan heads into it, and the robot
# goes around its rim once it has sensed the wall.
name: sensing_wall_3d
n: 3
workspace: {center: [0.0, 0.0, 0.0], radius: 8.0}
obstacles:
  - {center: [0.00, -3.00, -1.00], radius: 0.6}
  - {center: [0.00, -3.00, 0.00], radius: 0.6}
  - {center: [0.00, -3.00, 1.00], radius: 0.6}
  - {center: [0.00, -2.00, -2.00], radius: 0.6}
  - {center: [0.00, -2.00, -1.00], radius: 0.6}
  - {center: [0.00, -2.00, 0.00], radius: 0.6}
  - {center: [0.00, -2.00, 1.00], radius: 0.6}
  - {center: [0.00, -2.00, 2.00], radius: 0.6}
  - {center: [0.00, -1.00, -3.00], radius: 0.6}
  - {center: [0.00, -1.00, -2.00], radius: 0.6}
  - {center: [0.00, -1.00, -1.00], radius: 0.6}
  - {center: [0.00, -1.00, 0.00], radius: 0.6}
  - {center: [0.00, -1.00, 1.00], radius: 0.6}
  - {center: [0.00, -1.00, 2.00], radius: 0.6}
  - {center: [0.00, -1.00, 3.00], radius: 0.6}
  - {center: [0.00, 0.00, -3.00], radius: 0.6}
  - {center: [0.00, 0.00, -2.00], radius: 0.6}
  - {center: [0.00, 0.00, -1.00], radius: 0.6}
  - {center: [0.00, 0.00, 0.00], radius: 0.6}
  - {center: [0.00, 0.00, 1.00], radius: 0.6}
  - {center: [0.00, 0.00, 2.00], radius: 0.6}
  - {center: [0.00, 0.00, 3.00], radius: 0.6}
  - {center: [0.00, 1.00, -3.00], radius: 0.6}
  - {center: [0.00, 1.00, -2.00], radius: 0.6}
  - {center: [0.00, 1.00, -1.00], radius: 0.6}
  - {center: [0.00, 1.00, 0.00], radius: 0.6}
  - {center: [0.00, 1.00, 1.00], radius: 0.6}
  - {center: [0.00, 1.00, 2.00], radius: 0.6}
  - {center: [0.00, 1.00, 3.00], radius: 0.6}
  - {center: [0.00, 2.00, -2.00], radius: 0.6}
  - {center: [0.00, 2.00, -1.00], radius: 0.6}
  - {center: [0.00, 2.00, 0.00], radius: 0.6}
  - {center: [0.00, 2.00, 1.00], radius: 0.6}
  - {center: [0.00, 2.00, 2.00], radius: 0.6}
  - {center: [0.00, 3.00, -1.00], radius: 0.6}
  - {center: [0.00, 3.00, 0.00], radius: 0.6}
  - {center: [0.00, 3.00, 1.00], radius: 0.6}
start: [-6.0, 0.0, 0.0]
goal: [6.0, 0.0, 0.0]
goal_tolerance: 0.2
drift: {kind: zero}
diffusion: {kind: scalar, scale: 1.0}
planner: {spacing: 1.0}
controller: {variant: exact, M: 5.0}
sensing: {radius: 3.0}
seed: 0
