# compare_deployment_matched.yaml with the PAC (training-conditional) quantile, pac_delta 0.1:
# with probability >= 0.9 over the calibration set, each planner's coverage given that set is
# >= 1 - alpha (cct_drake.conformal.quantile). With 30 matched problems per planner a finite
# PAC quantile needs more found plans than the marginal one, so more cells are not
# certifiable; this config measures that cost.
#   cct-drake compare experiments/configs/compare_deployment_matched_pac.yaml --out DIR
#
# Planner comparison with the deployment-matched calibration: compare_planners.yaml with
# calibration.method: deployment-matched, so that each planner (rrt, trajopt from a straight
# line, rrt+trajopt) is calibrated on exactly the plans it deploys: plans of calibration
# problems tightened by a pilot radius (computed on the first 40 % of the calibration
# problems), executed on the true system, one plan per problem (cct_drake.conformal.matched).
#   cct-drake compare experiments/configs/compare_deployment_matched.yaml --out DIR
#
# The distribution and dynamics are those of dubins.yaml. A deployment-matched calibration
# certifies only its own planner's plans, so each planner is calibrated separately (mixing
# planners' plans, comparison.calibration_planners, is refused with this method). The test set
# is what costs time (three planners x two betas x three alphas per problem).
seed: 0
system:
  name: dubins
  dt: 0.1
  speed: 1.0
  max_turn_rate: 1.0
  betas: [0.05, 0.1]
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
calibration:
  n_problems: 50
  plans_per_problem: 10
  score: full-state
  method: deployment-matched
  pac_delta: 0.1
  pilot_fraction: 0.4
  pilot_iterations: 3
  pilot_margin: 0.1
evaluation:
  n_problems: 20
  alphas: [0.5, 0.3, 0.1]
  baseline: false
planners:
  - name: rrt
    max_iterations: 2000
    goal_bias: 0.05
    hold_steps: [1, 20]
  - name: trajopt
    initial_guess: straight-line
    solver: snopt
    hold_steps: 10
    max_iterations: 30
  - name: rrt+trajopt
    rrt: {max_iterations: 2000}
    trajopt: {solver: snopt, hold_steps: 10, segments_per_constraint: 4, max_iterations: 30,
              eps: 0.001, cost: control-effort}
