# dubins_mismatches.yaml's four mismatches (a 5 % slowdown, a 3 % turn-rate gain error, a
# 0.003 rad/s heading drift, clipped process noise of std 0.02) with every plan executed
# closed loop: tracked by time-varying LQR at the default weights (cct_drake/controllers/lqr.py),
# in calibration and deployment alike. The Dubins car's speed is fixed, so the slowdown's
# along-track error is not the turn rate's to correct; the other three are (docs/closed-loop.md).
#
#   cct-drake experiment experiments/configs/dubins_mismatches_closed_loop.yaml --out runs/mm_cl
seed: 0
system:
  name: dubins
  dt: 0.1
  speed: 1.0
  max_turn_rate: 1.0
  betas: [0.05]
  true_systems:
    - {label: gain=0.97, turn_gain: 0.97}
    - {label: drift=0.003, heading_drift: 0.003}
    - {label: noise=0.02, noise_std: 0.02, noise_clip: 0.06}
  noise_draws_per_plan: 3
problems:
  workspace: [0.0, 0.0, 25.0, 25.0]
  n_obstacles: 5
  obstacle_radius: [1.0, 3.0]
  goal_radius: 5.0
  min_goal_distance: 15.0
  horizon: 500
planner:
  name: rrt
  max_iterations: 2000
  goal_bias: 0.05
  hold_steps: [1, 20]
calibration:
  n_problems: 100
  plans_per_problem: 10
  score:
    - full-state
    - position
    - {name: time-normalized, norm: position, profile: fitted, fit_fraction: 0.3}
    - {name: displacement-normalized, norm: position}
    - {name: displacement-capsule, fit_fraction: 0.3}
    - {name: auto, fit_fraction: 0.3}
evaluation:
  n_problems: 100
  alphas: [0.7, 0.5, 0.3, 0.1]
  baseline: true
execution:
  controller: lqr
