# The paper's planar-quadrotor setting (quadrotor.yaml: dt = 0.001 s, the learned nominal
# model, 100 calibration problems x 10 RRT plans, 100 test problems, the paper's full-state
# score), with every plan executed closed loop: tracked by time-varying LQR on the nominal
# model's Jacobians along the plan, u_t = sat(u_t^plan + K_t (x_t - x_t^nominal))
# (cct_drake/controllers; docs/closed-loop.md). The calibration executes its plans under the
# same law, so the radius certifies the closed-loop execution; the nominal baseline is
# executed under it too.
#
#   cct-drake experiment experiments/configs/quadrotor_closed_loop.yaml --out runs/quadrotor_cl
#
# docs/closed-loop.md has the measured table beside the open-loop one (quadrotor.yaml).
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
  score: full-state
evaluation:
  n_problems: 100
  alphas: [0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
  baseline: true
execution:
  controller: lqr
  # Bryson's rule (cct_drake/controllers/lqr.py): one over the square of the deviation one
  # accepts, per coordinate (x, y, theta, v_x, v_y, omega) and per feedback control (dT, tau).
  # These are the defaults, written out.
  state_weights: [400.0, 400.0, 100.0, 25.0, 25.0, 4.0]
  control_weights: [0.04, 1.0]
