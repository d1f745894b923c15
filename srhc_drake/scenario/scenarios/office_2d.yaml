# An office floor (12 x 8 m) of four rooms: walls (0.1 m thick) and furniture as boxes, doors
# 0.9 m wide, a round post, an ellipse-shaped armchair and a triangular plant stand. The point
# robot goes from the lower-left room through three doors to the upper-right room; σ = 0.1 I.
name: office_2d
n: 2
world:
  workspace: {type: box, center: [6.0, 4.0], size: [12.0, 8.0]}
  obstacles:
    # wall x = 4, door y in [5.5, 6.4]
    - {type: box, center: [4.0, 2.75], size: [0.1, 5.5]}
    - {type: box, center: [4.0, 7.2], size: [0.1, 1.6]}
    # wall x = 8, door y in [1.0, 1.9]
    - {type: box, center: [8.0, 0.5], size: [0.1, 1.0]}
    - {type: box, center: [8.0, 4.95], size: [0.1, 6.1]}
    # wall y = 4 between x = 8 and 12, door x in [10.0, 10.9]
    - {type: box, center: [9.0, 4.0], size: [2.0, 0.1]}
    - {type: box, center: [11.45, 4.0], size: [1.1, 0.1]}
    # furniture
    - {type: box, center: [2.0, 3.0], size: [1.6, 0.8]}             # desk
    - {type: box, center: [0.4, 6.5], size: [0.6, 1.6]}             # cabinet
    - {type: box, center: [6.0, 4.0], size: [1.2, 2.0], yaw: 0.4}   # meeting table
    - {type: ball, center: [5.0, 1.5], radius: 0.2}                 # post
    - {type: ellipsoid, center: [6.2, 6.6], radii: [0.45, 0.3], yaw: 0.3}  # armchair
    - {type: box, center: [11.6, 2.0], size: [0.6, 1.8]}            # shelf
    - {type: box, center: [9.5, 7.5], size: [2.0, 0.8]}             # sofa
    - {type: polygon, vertices: [[11.0, 5.0], [11.7, 5.0], [11.7, 5.7]]}  # plant stand
start: [1.0, 1.0]
goal: [11.0, 7.0]
goal_tolerance: 0.1
drift: {kind: zero}
diffusion: {kind: scalar, scale: 0.1}
planner: {spacing: 0.6, eps_max: 0.1, R_max: 1.0}
controller: {variant: exact, M: 5.0, time_penalty: 50.0}  # σ = 0.1: without q the exact law takes ~R²/σ² = 100 s per domain
seed: 0
