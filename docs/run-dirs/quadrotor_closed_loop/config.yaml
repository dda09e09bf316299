seed: 0
system:
  name: quadrotor
  dt: 0.001
  mass: 1.0
  gravity: 9.8
  inertia: 0.25
  max_thrust_delta: 20.0
  max_torque: 4.0
  max_speed: 20.0
  max_angular_rate: 8.0
  max_tilt: 1.5707963267948966
  noise_std: 1.0
  noise_clip: 3.0
  nominal_model: null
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
  horizon: 2500
planner:
  name: rrt
  max_iterations: 75000
  goal_bias: 0.05
  hold_steps:
  - 50
  - 500
  goal_check: motion-end
  time_weight: 8.0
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
execution:
  controller: lqr
  state_weights:
  - 400.0
  - 400.0
  - 100.0
  - 25.0
  - 25.0
  - 4.0
  control_weights:
  - 0.04
  - 1.0
