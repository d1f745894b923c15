# A 2-D scene with a constant wind b = (0.3, 0.15) and anisotropic noise σ = diag(1.0, 0.5):
# no closed form exists, the controller solves the exit problem numerically per domain.
name: wind_2d
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [-2.5, -1.0], radius: 0.5}
  - {center: [-1.0, -2.5], radius: 0.4}
  - {center: [1.0, 0.5], radius: 0.5}
start: [-4.0, -4.0]
goal: [2.5, 2.0]
goal_tolerance: 0.2
drift: {kind: constant, velocity: [0.3, 0.15]}
diffusion: {kind: diagonal, diagonal: [1.0, 0.5]}
planner: {k_rule: fewest_domains}
controller: {variant: numerical, grid_r: 48, grid_theta: 96}
seed: 2
