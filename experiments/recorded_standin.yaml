# The recorded-executions round trip (experiments/recorded_guarantee.py): the Dubins case study
# of dubins_quick.yaml (same distribution, planner, 50 calibration problems x 10 RRT plans, the
# time-normalized position score), calibrated not on a simulated mismatch but on the executions of the
# stand-in robot of experiments/robot_standin.py (dead band, turn-dependent slip, noise), and
# judged at the three levels of the issue on 60 fresh test problems. (betas: a Dubins section
# needs a simulated true system; the round trip never executes on it.)
seed: 0
system:
  name: dubins
  dt: 0.1
  speed: 1.0
  max_turn_rate: 1.0
  betas: [0.0]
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
  n_problems: 50
  plans_per_problem: 10
  # a position tube whose radius grows along the plan as the stand-in's drift does, its
  # profile fitted on the first 30% of the problems (the README's "Scores and their
  # guarantees"); the paper's constant-radius score certifies few plans at 1 - alpha = 0.9
  score: {name: time-normalized, norm: position, profile: fitted}
evaluation:
  n_problems: 60
  alphas: [0.5, 0.3, 0.1]
