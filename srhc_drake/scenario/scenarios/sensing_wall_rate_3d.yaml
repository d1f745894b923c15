# Sensing at a control rate in 3-D (docs/sensing.md, "At a control rate"; docs/sampled_data.md
# §10): the disc-shaped wall of spheres of sensing_wall_3d across the straight line from the start
# to the goal, unknown until sensed (radius 4), executed by the sampled-data design at 100 Hz with
# ‖u‖ ≤ 10. The design keeps every recovery ball B(x_i, R_i + w) at least δ from every obstacle,
# known or not (pads δ + w ≈ 1.1 m), so the workspace is 10 m in radius (the rim of the wall at
# 3.6 m from the axis leaves room for the pads on both sides), and the start and the goal keep
# 3 m from its boundary.
name: sensing_wall_rate_3d
n: 3
workspace: {center: [0.0, 0.0, 0.0], radius: 10.0}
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
start: [-7.0, 0.0, 0.0]
goal: [7.0, 0.0, 0.0]
goal_tolerance: 0.2
drift: {kind: zero}
diffusion: {kind: scalar, scale: 1.0}
planner: {spacing: 1.0}
controller: {variant: bounded, M: 5.0, rate_hz: 100.0, u_max: 10.0}
sensing: {radius: 4.0}
simulation: {t_max: 60.0}
seed: 0
