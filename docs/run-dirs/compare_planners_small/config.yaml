seed: 0
system:
  name: dubins
  dt: 0.1
  speed: 1.0
  max_turn_rate: 1.0
  betas:
  - 0.05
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
  n_problems: 20
  plans_per_problem: 10
  max_attempts_per_problem: null
  score:
  - name: full-state
  method: sup-over-plans
  unplanned: skip
evaluation:
  n_problems: 6
  alphas:
  - 0.5
  - 0.3
  - 0.1
  baseline: false
  task_within_state_bounds: false
planners:
- name: rrt
  max_iterations: 2000
  goal_bias: 0.05
  hold_steps:
  - 1
  - 20
  goal_check: motion-end
- name: trajopt
  solver: snopt
  hold_steps: 10
  segments_per_constraint: 4
  cost: control-effort
  eps: 0.001
  feasibility_tolerance: 1.0e-06
  optimality_tolerance: 0.0001
  max_iterations: 30
  time_limit_s: null
  line_speed: 1.0
  active_distance: 3.0
  max_rounds: 3
  feasibility_first: true
  initial_guess: straight-line
- name: rrt+trajopt
  rrt:
    name: rrt
    max_iterations: 2000
    goal_bias: 0.05
    hold_steps:
    - 1
    - 20
    goal_check: motion-end
  trajopt:
    solver: snopt
    hold_steps: 10
    segments_per_constraint: 4
    cost: control-effort
    eps: 0.001
    feasibility_tolerance: 1.0e-06
    optimality_tolerance: 0.0001
    max_iterations: 30
    time_limit_s: null
    line_speed: 1.0
    active_distance: 3.0
    max_rounds: 3
    feasibility_first: true
comparison:
  calibration_planners: null
