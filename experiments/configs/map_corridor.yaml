# The paper's method and auto on a polygon map: a non-convex room with a comb-shaped
# obstacle whose teeth form corridors 3 wide, a U-shaped obstacle and a block
# (experiments/maps/corridor.wkt).
# Starts uniform in the free space, goal discs (radius 2.5) centred uniformly in the free space
# at least 10.0 from the start (the paper's sampling on a fixed world); the paper's nominal
# car, the paper's 5 % slowdown, a turn-rate gain error (3 % less turn than commanded) and a
# heading drift of 0.003 rad/s, as in dubins_mismatches.yaml.
# Checked (with the other map) by experiments/map_guarantee.py:
#   cct-drake experiment experiments/configs/map_corridor.yaml --out runs/map_corridor
#   python experiments/map_guarantee.py --out runs/map_guarantee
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
problems:
  map: ../maps/corridor.wkt
  n_obstacles: 0
  goal_radius: 2.5
  min_goal_distance: 10.0
  horizon: 600
planner:
  name: rrt
  max_iterations: 5000
  goal_bias: 0.05
  hold_steps: [1, 20]
calibration:
  n_problems: 60
  plans_per_problem: 5
  score:
    - full-state
    - position
    - {name: displacement-normalized, norm: position}
    - {name: auto, fit_fraction: 0.3}
evaluation:
  n_problems: 60
  alphas: [0.5, 0.3, 0.1]
  baseline: false
