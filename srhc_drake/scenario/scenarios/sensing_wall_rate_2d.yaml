# Sensing at a control rate (docs/sensing.md, "At a control rate"): a wall across the workspace
# with one gap, unknown until sensed, executed by the sampled-data design at 100 Hz with ‖u‖ ≤ 10.
# The design keeps every recovery ball B(x_i, R_i + w) at least δ from every obstacle (the pad
# δ + w ≈ 1.12 m for these settings), so the gap (y from 1.1 to 6.4, 5.3 m) is wide enough for
# the pad on both sides and domains of R ≈ 1 m in between; the wall's ends leave 2.4 m to the
# workspace boundary, which the pads close (δ + w and δ_W + w ≈ 1.12 m). From the start (sensing
# radius 4) nothing is in sight: the first plan runs straight at the lower wall, and the robot
# senses the wall piece by piece and goes up through the gap.
name: sensing_wall_rate_2d
n: 2
workspace: {center: [0.0, 0.0], radius: 12.0}
obstacles:
  - {center: [0.00, -9.00], radius: 0.6}
  - {center: [0.00, -8.50], radius: 0.6}
  - {center: [0.00, -7.50], radius: 0.6}
  - {center: [0.00, -6.50], radius: 0.6}
  - {center: [0.00, -5.50], radius: 0.6}
  - {center: [0.00, -4.50], radius: 0.6}
  - {center: [0.00, -3.50], radius: 0.6}
  - {center: [0.00, -2.50], radius: 0.6}
  - {center: [0.00, -1.50], radius: 0.6}
  - {center: [0.00, -0.50], radius: 0.6}
  - {center: [0.00, 0.50], radius: 0.6}
  - {center: [0.00, 7.00], radius: 0.6}
  - {center: [0.00, 8.00], radius: 0.6}
  - {center: [0.00, 9.00], radius: 0.6}
start: [-7.0, 1.0]
goal: [7.0, 1.0]
goal_tolerance: 0.2
drift: {kind: zero}
diffusion: {kind: scalar, scale: 1.0}
planner: {spacing: 1.0}
controller: {variant: bounded, M: 5.0, rate_hz: 100.0, u_max: 10.0}
sensing: {radius: 4.0}
simulation: {t_max: 60.0}
seed: 0
