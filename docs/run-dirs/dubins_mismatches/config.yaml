seed: 0
system:
  name: dubins
  dt: 0.1
  speed: 1.0
  max_turn_rate: 1.0
  betas:
  - 0.05
  true_systems:
  - beta: 0.0
    turn_gain: 0.97
    heading_drift: 0.0
    noise_std: 0.0
    noise_clip: 3.0
    label: gain=0.97
  - beta: 0.0
    turn_gain: 1.0
    heading_drift: 0.003
    noise_std: 0.0
    noise_clip: 3.0
    label: drift=0.003
  - beta: 0.0
    turn_gain: 1.0
    heading_drift: 0.0
    noise_std: 0.02
    noise_clip: 0.06
    label: noise=0.02
  noise_draws_per_plan: 3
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
  - name: position
  - name: time-normalized
    norm: position
    profile: fitted
    fit_fraction: 0.3
    floor: 0.001
  - name: displacement-normalized
    norm: position
    floor: 0.001
  - name: displacement-capsule
    fit_fraction: 0.3
    floor: 0.001
  - name: auto
    fit_fraction: 0.3
    floor: 0.001
    choose_by: success
    judge_problems: 50
  method: sup-over-plans
  unplanned: skip
evaluation:
  n_problems: 100
  alphas:
  - 0.7
  - 0.5
  - 0.3
  - 0.1
  baseline: true
  task_within_state_bounds: false
planners: []
comparison:
  calibration_planners: null
