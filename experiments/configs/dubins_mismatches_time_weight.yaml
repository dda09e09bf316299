# dubins_mismatches.yaml with the RRT's time-aware metric (planner.time_weight: 0.3 per s^2 of
# a node's plan time): the option shown on four kinds of mismatch, not only on the quadrotor's
# noise it was chosen for. Same problems, scores and true systems.
#   cct-drake experiment experiments/configs/dubins_mismatches_time_weight.yaml --out DIR
#   python experiments/guarantee_table.py DIR/summary.csv
# Measured (seed 0, 80 s on 2 cores): 96 of 96 cells with plans keep coverage and task
# completion >= 1 - alpha - 2 SE and certified failures <= alpha + 2 SE. Planner success at
# 1 - alpha = 0.5 / 0.9 against weight 0 (dubins_mismatches.yaml, README):
#   full-state       slowdown 0.69 / 0.57 (0.71 / 0.62)   gain 0.67 / 0.35 (0.62 / 0.22)
#                    drift    0.76 / 0.60 (0.69 / 0.55)   noise 0.76 / 0.62 (0.78 / 0.63)
#   time-normalized  slowdown 0.84 / 0.82 (0.93 / 0.92)   gain 0.70 / 0.72 (0.75 / 0.74)
#                    drift    0.89 / 0.88 (0.94 / 0.92)   noise 0.89 / 0.77 (0.93 / 0.90)
# The weight helps the paper's score under the gain error and the drift and costs the
# time-normalized score everywhere: on Dubins it is not a free improvement, hence default 0.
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
  time_weight: 0.3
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
