# The paper's Section V.A example (Fig. 2): a point robot in W = B(0, 10) with two small obstacles,
# dx = u dt + dW (b = 0, σ = I), from (-3, -3) to the origin.
name: paper_fig2
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [-3.0, -1.0], radius: 0.2}
  - {center: [-2.0, -2.0], radius: 0.2}
start: [-3.0, -3.0]
goal: [0.0, 0.0]
goal_tolerance: 0.2
drift: {kind: zero}
diffusion: {kind: scalar, scale: 1.0}
planner: {k_rule: fewest_domains}
controller: {variant: exact, M: 5.0}
seed: 0
