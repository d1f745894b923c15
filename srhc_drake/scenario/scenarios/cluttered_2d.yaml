# A cluttered 2-D sphere world: ten obstacles, some close together, b = 0, σ = 0.5 I.
name: cluttered_2d
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [-4.0, -3.0], radius: 0.8}
  - {center: [-2.6, -3.4], radius: 0.5}
  - {center: [-3.0, -0.5], radius: 0.7}
  - {center: [-1.0, -1.5], radius: 0.6}
  - {center: [0.2, -0.3], radius: 0.5}
  - {center: [1.0, 1.4], radius: 0.7}
  - {center: [2.2, 0.9], radius: 0.4}
  - {center: [3.0, 3.0], radius: 0.6}
  - {center: [-0.5, 2.5], radius: 0.8}
  - {center: [4.5, 1.5], radius: 0.5}
start: [-6.0, -5.0]
goal: [5.0, 4.0]
goal_tolerance: 0.15
drift: {kind: zero}
diffusion: {kind: scalar, scale: 0.5}
planner: {spacing: 0.8}
controller: {variant: exact, M: 5.0}
seed: 1
