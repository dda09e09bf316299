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
  noise_draws_per_plan: 1
problems:
  n_obstacles: 0
  obstacle_radius:
  - 1.0
  - 3.0
  goal_radius: 3.0
  min_goal_distance: 12.0
  horizon: 600
  map: ../../../experiments/maps/office.yaml
planner:
  name: rrt
  max_iterations: 3000
  goal_bias: 0.05
  hold_steps:
  - 1
  - 20
  goal_check: motion-end
calibration:
  n_problems: 60
  plans_per_problem: 5
  max_attempts_per_problem: null
  score:
  - name: full-state
  - name: position
  - name: displacement-normalized
    norm: position
    floor: 0.001
  - name: auto
    fit_fraction: 0.3
    floor: 0.001
    choose_by: success
    judge_problems: 50
  method: sup-over-plans
  unplanned: skip
evaluation:
  n_problems: 60
  alphas:
  - 0.5
  - 0.3
  - 0.1
  baseline: false
  task_within_state_bounds: false
planners: []
comparison:
  calibration_planners: null
