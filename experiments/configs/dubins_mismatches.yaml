# Mismatches of other kinds than the paper's slowdown, so that no score or method is shown
# only on the mismatch it was tuned on: the paper's Dubins distribution and nominal car, and
# four true systems of comparable size (the full-state radius at 1 - alpha = 0.5 is 0.73-1.14
# for all four, measured with dubins_mismatches.yaml): a 5 % slowdown (the paper's kind), a turn-rate gain error (the car turns 3 % less
# than commanded), a heading drift of 0.003 rad/s (0.09 rad over a 30-s plan), and clipped
# Gaussian process noise (std 0.02 units/s on x, y and heading, clipped at 3 std; each
# calibration plan executed 3 times). Five scores on the same calibration plans, and `auto`,
# which chooses one of them per level on the 30 % fit split and 50 selection problems
# (cct_drake.workflows.calibration.auto_score). (A first
# try with a 10 % gain error, 0.02 rad/s drift and 0.3 noise gave full-state radii of 4-16
# and a planner success of at most 0.09 for every score on those three systems.)
#   cct-drake experiment experiments/configs/dubins_mismatches.yaml --out runs/mismatches
# dubins_mismatches_matched.yaml is the same with the deployment-matched calibration.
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
