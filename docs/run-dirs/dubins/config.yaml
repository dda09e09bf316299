seed: 0
system:
  name: dubins
  dt: 0.1
  speed: 1.0
  max_turn_rate: 1.0
  betas:
  - 0.05
  - 0.1
  - 0.15
  - 0.2
  true_systems: []
  noise_draws_per_plan: 1
problems:
  workspace:
  - 0.0
  - 0.0
  - 25.0
  - 25.0
  n_obstacles: 5
  obstacle_radius:
  - 1.0
  - 3.0
  goal_radius: 5.0
  min_goal_distance: 15.0
  horizon: 500
planner:
  name: rrt
  max_iterations: 2000
  goal_bias: 0.05
  hold_steps:
  - 1
  - 20
  goal_check: motion-end
calibration:
  n_problems: 100
  plans_per_problem: 10
  max_attempts_per_problem: null
  score:
  - name: full-state
  method: sup-over-plans
  unplanned: skip
evaluation:
  n_problems: 100
  alphas:
  - 0.7
  - 0.6
  - 0.5
  - 0.4
  - 0.3
  - 0.2
  - 0.1
  baseline: true
  task_within_state_bounds: false
planners: []
comparison:
  calibration_planners: null
