# dubins_deployment_matched.yaml with the PAC (training-conditional) quantile, pac_delta 0.1:
# with probability >= 0.9 over the calibration set, the coverage given that set is >= 1 - alpha
# (cct_drake.conformal.quantile), where the marginal quantile gives >= 1 - alpha on average over
# calibration sets only. The deployment-matched quantile is exact rather than conservative, so
# with the marginal quantile one calibration set covers below 1 - alpha about half the time
# (30 draws at beta = 0.05, 1 - alpha = 0.5: mean 0.503, per draw 0.28-0.71); this config shows
# what a per-set guarantee costs in radius and planner success.
#   cct-drake experiment experiments/configs/dubins_deployment_matched_pac.yaml --out DIR
#
# The paper's Dubins setting (dubins.yaml: four true systems slowed by beta_v, 100 + 100
# problems, 1 - alpha in {0.3..0.9}, the paper's full-state score) with the deployment-matched
# calibration (cct_drake.conformal.matched) instead of the paper's sup over 10 plans: a pilot
# radius per level from the first 40 calibration problems (the paper's quantile there, then three
# fixed-point rounds of RRT plans on problems tightened by it, widened by 10 %), then one RRT
# plan per remaining problem on the problem tightened by the pilot, executed on the true
# system; the quantile of those scores certifies. Guarantee: P(certified and task failed |
# plan returned) <= alpha, for the RRT planning on pilot-tightened problems.
#
# Dynamics: unit speed, dt = 0.1 s, |u| <= 1 rad/s (turning radius 1). The 25 x 25 workspace is
# crossed in a few hundred steps, so the horizon H = 500 steps (50 s) never binds on a
# reasonable path, and holding random controls 1-20 steps (0.1-2 s) lets the RRT make both
# tight turns and long straight runs: it solves ~93% of sampled problems within the paper's
# 2,000 iterations (the rest mostly start close to an obstacle facing it, and no unit-speed car
# can avoid that).
seed: 0
system:
  name: dubins
  dt: 0.1
  speed: 1.0
  max_turn_rate: 1.0
  betas: [0.05, 0.10, 0.15, 0.20]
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
  score: full-state
  method: deployment-matched
  pilot_fraction: 0.4
  pilot_iterations: 3
  pilot_margin: 0.1
  pac_delta: 0.1
evaluation:
  n_problems: 100
  alphas: [0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
  baseline: true
