# BARN world 0 (the-barn-challenge, MIT licence: srhc_drake/scenario/data/barn/LICENSE): a field of
# touching posts of radius 0.075 m read from the shipped Gazebo file, its section at 0.1 m; point
# robot, b = 0, σ = 0.1 I, from (-2, 3) to (-2, 13) as the challenge defines the task.
name: barn_0
n: 2
world: {barn: 0}
start: [-2.0, 3.0]
goal: [-2.0, 13.0]
goal_tolerance: 0.1
drift: {kind: zero}
diffusion: {kind: scalar, scale: 0.1}
planner: {spacing: 0.5, eps_max: 0.1, R_max: 1.0}
controller: {variant: exact, M: 5.0, time_penalty: 50.0}  # σ = 0.1: without q the exact law takes ~R²/σ² = 100 s per domain
seed: 0
