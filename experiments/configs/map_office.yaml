# The paper's method and auto on a ROS map_server occupancy grid: a 40 x 40 office (100 x 100
# cells of 0.4) with a divider, a diagonal wall, two shelves, a round table, a hollow pillar
# and a patch of unknown floor (experiments/maps/office.yaml + office.pgm, drawn by
# experiments/make_occupancy_map.py). Unknown cells are obstacles; the grid is polygonised
# with the default tolerance, one cell (docs/maps.md, "Occupancy grids").
# Starts uniform in the free space, goal discs (radius 3.0) centred uniformly in the free space
# at least 12.0 from the start (the paper's sampling on a fixed world); the paper's nominal
# car, the paper's 5 % slowdown, a turn-rate gain error (3 % less turn than commanded) and a
# heading drift of 0.003 rad/s, as in map_warehouse.yaml.
#   cct-drake experiment experiments/configs/map_office.yaml --out runs/map_office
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
  map: ../maps/office.yaml
  n_obstacles: 0
  goal_radius: 3.0
  min_goal_distance: 12.0
  horizon: 600
planner:
  name: rrt
  max_iterations: 3000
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
