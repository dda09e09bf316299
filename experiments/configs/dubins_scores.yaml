# The paper's Dubins setting (dubins.yaml: 100 calibration problems x 10 RRT plans, 100 test
# problems, four slowdowns beta) run with five nonconformity scores on the same plans:
#   full-state               the paper's: one radius q at every step, over (x, y, theta);
#   position                 the norm over (x, y) only (the sets constrain nothing else);
#   time-normalized          radius q * sigma_t, sigma fitted on the first 30 calibration
#                            problems (the other 70 give the quantile);
#   displacement-normalized  radius q * (floor + distance of the nominal from the start);
#   displacement-capsule     a capsule along the displacement from the start, its shape fitted
#                            on the first 30 calibration problems.
# The slowdown's deviation is beta * (distance from the start), zero at t = 0 and growing
# along the plan, so a constant radius erodes the free space around the start for nothing; and
# it points back at the start, so a ball as wide as it is long wastes the rest.
seed: 0
system:
  name: dubins
  dt: 0.1
  speed: 1.0
  max_turn_rate: 1.0
  betas: [0.05, 0.10, 0.15, 0.20]
problems:
  workspace: [0.0, 0.0, 25.0, 25.0]
  n_obstacles: 5
  obstacle_radius: [1.0, 3.0]
  goal_radius: 5.0
  min_goal_distance: 15.0
  horizon: 500
planner:
  name: rrt
  max_iterations: 2000
  goal_bias: 0.05
  hold_steps: [1, 20]
calibration:
  n_problems: 100
  plans_per_problem: 10
  score:
    - full-state
    - position
    - name: time-normalized
      norm: position
      profile: fitted
      fit_fraction: 0.3
      floor: 0.001
    - name: displacement-normalized
      norm: position
    - name: displacement-capsule
      fit_fraction: 0.3
evaluation:
  n_problems: 100
  alphas: [0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
  baseline: true
