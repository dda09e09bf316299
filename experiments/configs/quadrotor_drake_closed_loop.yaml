# The paper's method on a true system that no formula of the package describes: the planar
# quadrotor simulated by Drake (a MultibodyPlant on a planar joint with two propellers, rotor
# lag and linear drag, integrated by Drake's Simulator at a tenth of the plan's step, controls
# held zero-order; the paper's disturbance), planned on the shipped learned model of the
# dt = 0.01 s quadrotor (quadrotor_dt0.01.yaml's dynamics, bounds and RRT), executed closed loop
# (LQR tracking at the default weights, cct_drake/controllers/lqr.py). quadrotor_drake.yaml is
# the same open loop.
# 50 calibration problems x 10 plans, 50 test problems, the paper's full-state score.
#
#   cct-drake experiment experiments/configs/quadrotor_drake_closed_loop.yaml --out runs/drake_cl
#
# docs/closed-loop.md has the measured table.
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
  noise_draws_per_plan: 1
  true_systems:
    # The vehicle simulated by Drake (cct_drake/dynamics/drake_quadrotor.py): rotor lag 0.02 s,
    # linear drag 0.1 N s/m (0.5 N at 5 m/s against the 9.8 N of hover), angular drag
    # 0.01 N m s, propellers 0.25 m from the centre, 10 Runge-Kutta steps per plan step.
    - label: drake
      simulator: drake
      rotor_time_constant: 0.02
      linear_drag: 0.1
      angular_drag: 0.01
      arm_length: 0.25
      substeps: 10
problems:
  workspace: [0.0, 0.0, 25.0, 25.0]
  n_obstacles: 5
  obstacle_radius: [1.0, 3.0]
  goal_radius: 5.0
  min_goal_distance: 15.0
  horizon: 250
planner:
  name: rrt
  max_iterations: 75000
  goal_bias: 0.05
  hold_steps: [5, 50]
calibration:
  n_problems: 50
  plans_per_problem: 10
  score: full-state
evaluation:
  n_problems: 50
  alphas: [0.7, 0.5, 0.3, 0.1]
  baseline: true
execution:
  controller: lqr
