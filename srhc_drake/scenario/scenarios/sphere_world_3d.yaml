# A 3-D sphere world (n = 3) with five spherical obstacles, b = 0, σ = 0.7 I.
name: sphere_world_3d
n: 3
workspace: {center: [0.0, 0.0, 0.0], radius: 8.0}
obstacles:
  - {center: [-2.0, -2.0, -1.0], radius: 0.6}
  - {center: [-0.5, -1.0, 0.5], radius: 0.5}
  - {center: [1.0, 0.5, -0.5], radius: 0.6}
  - {center: [0.0, 1.5, 1.5], radius: 0.5}
  - {center: [2.0, 2.0, 1.0], radius: 0.4}
start: [-3.5, -3.0, -2.0]
goal: [3.0, 3.0, 2.0]
goal_tolerance: 0.2
drift: {kind: zero}
diffusion: {kind: scalar, scale: 0.7}
planner: {k_rule: fewest_domains, spacing: 1.0}
# At a control rate the design runs the time-penalised law, q = 5 (docs/sampled_data.md §9):
# with q = 0 it is not live at the design's 20 s horizon (24 domains, σ = 0.7).
controller: {variant: exact, M: 5.0, rate_time_penalty: 5.0}
seed: 3
