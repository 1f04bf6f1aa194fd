# A vehicle crossing the reference route (issue 17): the reference scenario of the paper
# (4x8 lattice, {low, high}, start (0,0,low), goal (1,5,any), depth 3) with a car two cells
# long that enters from the left along row 3 at 2 cells per step. It is on (0,3) and (1,3),
# where every route crosses row 3, during steps 0 and 1, so the vehicle must wait one step
# (at the start, at (0,2) or at (1,2)) and cross behind it in step 2.
# Expected: 4 valid sequences of 512 over 2 paths in space (static reference: 16 over 12),
# each a 2-primitive path with its wait in one place ([4,0,3], [0,4,3], [6,0,1], [0,6,1]);
# A*: cost 5.162 (codes [0, 4, 3]: wait, then the static optimum), goal at step 3.
name: crossing
lattice: {width: 4, height: 8, classes: [low, high]}
primitives: ../primitives/paper_velocity.yaml
start: [0, 0, low]
goals: [[1, 5]]        # any velocity class
depth: 3
obstacles: []
step_duration_s: 1.0
moving_obstacles:
  - {name: car, cells: [[-1, 3], [-2, 3]], velocity: [2, 0]}
