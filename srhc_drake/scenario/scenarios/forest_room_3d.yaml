# A 3-D room (8 x 6 x 3 m) with twelve floor-to-ceiling posts and two shelves, read through Drake
# from the SDFormat file ../data/scenes/forest_room.sdf; the free space is the room box less the
# shapes. For the quadrotor (--robot quadrotor) or a point robot; b = 0, σ = 0.2 I. The goal is
# 0.6 m above the shelf near it, so the quadrotor's padded world (0.25 m) holds it.
name: forest_room_3d
n: 3
world:
  file: ../data/scenes/forest_room.sdf
  workspace: {type: box, center: [4.0, 3.0, 1.5], size: [8.0, 6.0, 3.0]}
start: [0.6, 0.6, 1.0]
goal: [7.4, 5.4, 2.4]
goal_tolerance: 0.1
drift: {kind: zero}
diffusion: {kind: scalar, scale: 0.2}
planner: {spacing: 0.6, eps_max: 0.1, R_max: 1.0}
controller: {variant: exact, M: 5.0}
seed: 0
