# OMPL's control planners beside ours (issue 15): rrt, rrt+trajopt, ompl-rrt (oc.RRT),
# ompl-kpiece (oc.KPIECE1) and ompl-est (oc.EST) on the same tightened test problems with the
# same calibration settings and alpha grid as compare_planners.yaml:
#   cct-drake compare experiments/configs/compare_ompl.yaml --out DIR
# Needs the optional OMPL package (pip install -e ".[ompl]"); the ompl-* planners are
# cct_drake/planners/ompl.py, registered there.
#
# Each planner is calibrated with its own plans, so each one's certificate covers the plans it
# deploys. The OMPL entries take the rrt section's keys: the same budget, control durations
# and goal bias (only oc.RRT can be given another goal bias than OMPL's 0.05 through OMPL
# 2.0.1's Python bindings; see cct_drake/planners/ompl.py). OMPL calls Python once per
# propagation step, so its planners take 10-300x our RRT's time per plan on Dubins
# (experiments/bench.py).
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
evaluation:
  n_problems: 20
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
