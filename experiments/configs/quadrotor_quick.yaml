# A small version of quadrotor.yaml for the README quick start and CI (~30 s on 2 cores):
# 20 calibration problems x 10 plans, 20 test problems, four levels; the paper's N = 75,000.
# Same dynamics, learned nominal model, problem distribution and horizon as quadrotor.yaml
# (see the comments there).
seed: 0
system:
  name: quadrotor
  dt: 0.05
  max_thrust_delta: 5.0
  max_torque: 2.0
  max_speed: 5.0
  max_angular_rate: 5.0
  noise_std: 1.0
  noise_clip: 3.0
  noise_draws_per_plan: 1
problems:
  horizon: 200
planner:
  name: rrt
  max_iterations: 75000
  goal_bias: 0.05
  hold_steps: [1, 20]
calibration:
  n_problems: 20
  plans_per_problem: 10
  score: full-state
evaluation:
  n_problems: 20
  alphas: [0.7, 0.5, 0.3, 0.1]
  baseline: true
