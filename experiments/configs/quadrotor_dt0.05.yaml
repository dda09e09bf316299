# NEGATIVE RESULT, kept for the record: the first quadrotor setting (dt = 0.05 s, |dT| <= 5,
# |tau| <= 2, |v| <= 5, |omega| <= 5, H = 200 steps = 10 s, controls held 1-20 steps). It is
# NOT the paper-size experiment any more; experiments/configs/quadrotor.yaml is (dt = 0.001).
# Measured outcome (with the learned checkpoint trained for this dt, commit 0576aca):
# calibrated full-state q = 209 at 1 - alpha = 0.3 and 368 at 0.9, so every tightened problem
# is empty (planner success 0 at every level); the nominal RRT finds plans for 90% of the test
# problems and the true system completes none. With the analytic nominal model (below, so
# this config still runs: the shipped checkpoint is trained for dt = 0.01) the quick-size
# calibration (10 problems x 5 plans) gives q = 145 / 197 / 295 (full-state) and
# 131 / 183 / 282 (position) at 1 - alpha = 0.3 / 0.5 / 0.9: the disturbance alone, acting
# open loop for 5-10 s, produces these deviations.
#
# Original comments of this setting: one stochastic true system, a learned
# nominal model, 100 calibration problems x 10 RRT plans each, 100 test problems,
# 1 - alpha in {0.3..0.9}, RRT with N = 75,000 iterations.
#
# Dynamics (the paper gives m, g, I and the disturbance; the rest is chosen here, see
# cct_drake/dynamics/quadrotor.py): dt = 0.05 s, |dT| <= 5, |tau| <= 2, |v_x|, |v_y| <= 5,
# |omega| <= 5, |theta| <= pi/2. Disturbance N(0, 1) per component, clipped to [-3, 3].
# The nominal model is the analytic noiseless model (nominal_model: analytic below): no shipped
# checkpoint is trained for dt = 0.05.
#
# Horizon: H = 200 steps (10 s). The workspace is crossed in 3-4 s at top speed, but the RRT's
# random held controls (1-20 steps, 0.05-1 s) give slower paths: with N = 75,000 it solves
# ~29/30 sampled problems at H = 200 and only ~12/30 at H = 100 (experiments/bench_quadrotor.py).
#
# Caveat, measured: open-loop deviations of multi-second plans are large here. The disturbance
# is an acceleration (deviations grow roughly like t^2.5, see cct_drake/dynamics/quadrotor.py),
# and the learned model's small one-step error (relative RMSE ~0.5-1%) compounds too: on RRT
# plans of 110-190 steps its rollout differs from the analytic one by 0.2-17 in the full-state
# norm. With noise_std = 1 this config calibrates q = 209 at 1 - alpha = 0.3 (368 at 0.9), far
# above the goal radius, so every tightened problem is empty (planner success 0); the nominal
# RRT finds plans for 90% of the test problems, none of which the true system completes.
seed: 0
system:
  name: quadrotor
  dt: 0.05
  mass: 1.0
  gravity: 9.8
  inertia: 0.25
  max_thrust_delta: 5.0
  max_torque: 2.0
  max_speed: 5.0
  max_angular_rate: 5.0
  max_tilt: 1.5707963267948966
  noise_std: 1.0
  noise_clip: 3.0
  noise_draws_per_plan: 1
  nominal_model: analytic
problems:
  workspace: [0.0, 0.0, 25.0, 25.0]
  n_obstacles: 5
  obstacle_radius: [1.0, 3.0]
  goal_radius: 5.0
  min_goal_distance: 15.0
  horizon: 200
planner:
  name: rrt
  max_iterations: 75000
  goal_bias: 0.05
  hold_steps: [1, 20]
calibration:
  n_problems: 100
  plans_per_problem: 10
  score: full-state
evaluation:
  n_problems: 100
  alphas: [0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
  baseline: true
