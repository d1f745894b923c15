"""Small scenarios shared by the Monte Carlo, durable-study and distributed tests."""

#: one obstacle beside a straight run from (−3, 0) to the goal; σ = 0.5 I, bounded M = 2
SMALL_SCENE = """
name: small
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [-1.5, 1.6], radius: 0.5}
start: [-3.0, 0.0]
goal: [0.0, 0.0]
goal_tolerance: 0.2
drift: {kind: zero}
diffusion: {kind: scalar, scale: 0.5}
controller: {variant: exact, M: 2.0}
simulation: {t_max: 100.0}
"""

#: template (str.format with ``obstacle`` and ``radius``): one obstacle near the line from (−3, 0)
#: to the goal, σ = 0.5 I
LINE_SCENE_TEMPLATE = """
name: line
n: 2
workspace: {{center: [0.0, 0.0], radius: 10.0}}
obstacles:
  - {{center: {obstacle}, radius: {radius}}}
start: [-3.0, 0.0]
goal: [0.0, 0.0]
goal_tolerance: 0.2
drift: {{kind: zero}}
diffusion: {{kind: scalar, scale: 0.5}}
planner: {{gamma_slope: 0.001, spacing: 1.0}}
"""
