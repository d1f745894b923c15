# A low-noise keep-in scene (issue 17): a point robot in the unit disc, dx = u dt + 0.1 dW,
# from (0.1, 0) to a goal 0.1 from the boundary. The energy-optimal exit-time law barely pushes
# at this noise level (mean time to goal ≈ 23 s); a time penalty q trades energy for time.
name: keep_in_disc
n: 2
workspace: {center: [0.0, 0.0], radius: 1.0}
obstacles: []
start: [0.1, 0.0]
goal: [0.9, 0.0]
goal_tolerance: 0.05
drift: {kind: zero}
diffusion: {kind: scalar, scale: 0.1}
controller: {variant: exact}
seed: 0
