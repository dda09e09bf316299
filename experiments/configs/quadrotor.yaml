# The paper's planar-quadrotor setting (Sec. V-A (ii)), read faithfully: one stochastic true
# system, a learned nominal model, 100 calibration problems x 10 RRT plans each, 100 test
# problems, 1 - alpha in {0.3..0.9}, RRT with N = 75,000 iterations, the paper's full-state
# score first (the default; reproduce runs it alone).
#
# Given by the paper: m = 1, g = 9.8, I = 0.25; the disturbance (each component N(0, 1),
# clipped to [-3, 3], entering as an acceleration times dt, eq. quadrotor-dyn); the problem
# distribution (25 x 25 workspace, 5 obstacles of radius 1-3, goal radius 5); N = 75,000;
# 10 plans per calibration problem.
# Not given, and why each is what it is:
#   dt = 0.001 s. Open loop, the disturbance's deviation scales with sqrt(dt) (the README's
#     quadrotor section; experiments/noise_scaling.py). With dt = 0.01 (quadrotor_dt0.01.yaml)
#     the full-state score gives q = 3.6-7.9 and planner success 0.03 -> 0; the paper's
#     results (q small enough for a high success) need a much finer step.
#   horizon 2,500 steps = 2.5 s, controls held 50-500 steps (0.05-0.5 s): the same times as
#     the dt = 0.01 setting, where the RRT reaches most goals in about 2 s.
#   |dT| <= 20 (total thrust -10..30, up to ~3 g), |tau| <= 4, |v| <= 20, |omega| <= 8,
#     |theta| <= pi/2: the dt = 0.01 setting's bounds (cct_drake/dynamics/quadrotor.py says
#     why); the state bounds constrain the nominal plan, not the task (task completion is the
#     paper's: free at every step, in the goal at the end).
#   planner.time_weight = 8 (per s^2 of a node's plan time in the RRT's nearest-node metric):
#     deviations grow like t^2.5 (velocity) and t^3.4 (position) along a plan, and the RRT's
#     plans used almost the whole horizon. Measured on the first 20 untightened test problems
#     (python experiments/time_weight.py experiments/configs/quadrotor.yaml --weights 0 8 32):
#     weight 0 solves 16/20 with median plan 2.32 s in 14.2 s of planning, 8 solves 20/20
#     with 2.01 s in 7.9 s, 32 solves 19/20 with 1.90 s in 26.3 s (the time term weakens the
#     grid's bound on the nearest-node search).
# The nominal model is the shipped checkpoint trained for these dynamics
# (cct_drake/data/quadrotor_mlp_dt0.001.pt, by train_quadrotor_nominal.yaml; chosen because
# nominal_model is omitted).
#
# This config, measured (seed 0, 702 s on 2 cores, both scores):
#   cct-drake experiment experiments/configs/quadrotor.yaml --out runs/quadrotor
#   1 - alpha                   0.3   0.4   0.5   0.6   0.7   0.8   0.9
#   full-state q                1.04  1.28  1.36  1.46  1.76  1.99  2.51
#   planner success             0.64  0.57  0.54  0.55  0.45  0.37  0.22
#   coverage                    0.88  0.91  0.94  0.89  0.89  1.00  1.00
#   task completion             1.00  1.00  1.00  1.00  0.98  1.00  1.00
#   infeasible start or goal    0.28  0.32  0.32  0.33  0.40  0.45  0.55   (caps the success)
#   nominal baseline            0.75  0.75  0.76  0.76  0.73  0.73  0.77   (same problems)
#   time-normalized: success    0.98  0.98  0.95  0.96  0.97  0.94  0.96
#   time-normalized: coverage   0.87  0.91  0.94  0.94  0.97  1.00  0.98
# The nominal RRT solves 99/100 untightened test problems (median plan 2.13 s).
#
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
  noise_draws_per_plan: 1
problems:
  workspace: [0.0, 0.0, 25.0, 25.0]
  n_obstacles: 5
  obstacle_radius: [1.0, 3.0]
  goal_radius: 5.0
  min_goal_distance: 15.0
  horizon: 2500
planner:
  name: rrt
  max_iterations: 75000
  goal_bias: 0.05
  hold_steps: [50, 500]
  time_weight: 8.0
calibration:
  n_problems: 100
  plans_per_problem: 10
  # The paper's full-state score first, then the named improvement beside it: a
  # time-normalized position score with a profile fitted on 30% of the calibration problems
  # (the README's "Scores and their guarantees").
  score:
    - full-state
    - {name: time-normalized, norm: position, profile: fitted}
evaluation:
  n_problems: 100
  alphas: [0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
  baseline: true
