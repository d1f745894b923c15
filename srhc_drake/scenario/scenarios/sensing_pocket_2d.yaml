# Sensing (docs/sensing.md): a dead-end pocket (overlapping balls) open towards the start, with the
# goal behind it, unknown until sensed (radius 3). The first plan runs straight into the pocket;
# once its back wall is known the navigation function of the known obstacles sends the robot back
# out (past the start) and around. With full knowledge no plan exists from this start (the
# overlapping balls leave a spurious minimum inside the pocket); with radius 2.5 and spacing 0.8
# the planner oscillates between the pocket and its mouth (livelock). docs/sensing.md has both.
name: sensing_pocket_2d
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [2.0, -3.0], radius: 0.45}
  - {center: [2.0, -2.2], radius: 0.45}
  - {center: [2.0, -1.4], radius: 0.45}
  - {center: [2.0, -0.6], radius: 0.45}
  - {center: [2.0, 0.2], radius: 0.45}
  - {center: [2.0, 1.0], radius: 0.45}
  - {center: [2.0, 1.8], radius: 0.45}
  - {center: [2.0, 2.6], radius: 0.45}
  - {center: [-2.0, 3.0], radius: 0.45}
  - {center: [-2.0, -3.0], radius: 0.45}
  - {center: [-1.2, 3.0], radius: 0.45}
  - {center: [-1.2, -3.0], radius: 0.45}
  - {center: [-0.4, 3.0], radius: 0.45}
  - {center: [-0.4, -3.0], radius: 0.45}
  - {center: [0.4, 3.0], radius: 0.45}
  - {center: [0.4, -3.0], radius: 0.45}
  - {center: [1.2, 3.0], radius: 0.45}
  - {center: [1.2, -3.0], radius: 0.45}
start: [-7.0, 0.0]
goal: [6.0, 0.0]
goal_tolerance: 0.2
drift: {kind: zero}
diffusion: {kind: scalar, scale: 1.0}
# inclusion_margin 0.07 = 2.2 σ√h (h = 1 ms): every entry into a domain lies at least that far
# inside its outer sphere, where Drake's held noise resolves the law (docs/sensing.md, cause 2)
planner: {spacing: 1.0, inclusion_margin: 0.07}
controller: {variant: exact, M: 5.0}
sensing: {radius: 3.0}
seed: 0
