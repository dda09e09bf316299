# compare_ompl.yaml's planners on true systems of other kinds than the slowdown: a turn-rate
# gain error, a heading drift and clipped process noise (the mismatches of
# dubins_mismatches.yaml), each planner calibrated with its own plans:
#   cct-drake compare experiments/configs/compare_ompl_mismatches.yaml --out DIR
# The guarantee is shown only where it holds on systems the method was not tuned on.
seed: 0
system:
  name: dubins
  dt: 0.1
  speed: 1.0
  max_turn_rate: 1.0
  betas: []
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
calibration:
  n_problems: 50
  plans_per_problem: 10
  score: full-state
evaluation:
  n_problems: 30
  alphas: [0.5, 0.3, 0.1]
  baseline: false
planners:
  - name: rrt
    max_iterations: 2000
    goal_bias: 0.05
    hold_steps: [1, 20]
  - name: rrt+trajopt
    rrt: {max_iterations: 2000}
    trajopt: {solver: snopt, hold_steps: 10, segments_per_constraint: 4, max_iterations: 30,
              eps: 0.001, cost: control-effort}
  - name: ompl-rrt
    max_iterations: 2000
    goal_bias: 0.05
    hold_steps: [1, 20]
  - name: ompl-kpiece
    max_iterations: 2000
    goal_bias: 0.05
    hold_steps: [1, 20]
  - name: ompl-est
    max_iterations: 2000
    goal_bias: 0.05
    hold_steps: [1, 20]
