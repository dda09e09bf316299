seed: 0
system:
  name: quadrotor
  dt: 0.01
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
  true_systems:
  - rotor_time_constant: 0.02
    linear_drag: 0.1
    angular_drag: 0.01
    arm_length: 0.25
    substeps: 10
    label: drake
    simulator: drake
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
  horizon: 250
planner:
  name: rrt
  max_iterations: 75000
  goal_bias: 0.05
  hold_steps:
  - 5
  - 50
  goal_check: motion-end
calibration:
  n_problems: 50
  plans_per_problem: 10
  max_attempts_per_problem: null
  score:
  - name: full-state
  method: sup-over-plans
  unplanned: skip
evaluation:
  n_problems: 50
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
