# A small version of quadrotor_dt0.01.yaml (the dt = 0.01 s setting; the paper-faithful
# quadrotor.yaml uses dt = 0.001 s) for the README quick start and CI (~75 s on one core):
# 20 calibration problems x 10 plans, 20 test problems, four levels; the paper's N = 75,000.
# Same dynamics (dt = 0.01 s, |dT| <= 20, |v| <= 20), learned nominal model, problem
# distribution, horizon (2.5 s) and time-normalized position score as quadrotor_dt0.01.yaml (see the
# comments there for why and for the measurements). Measured (seed 0):
#   cct-drake experiment experiments/configs/quadrotor_quick.yaml --out runs/quad_quick
#   1 - alpha          0.3   0.5   0.7   0.9
#   q                  1.19  1.46  1.53  1.60
#   planner success    0.45  0.60  0.35  0.30
#   coverage           0.89  1.00  1.00  1.00
#   task completion    0.89  0.83  1.00  0.83
#   nominal baseline   0.44  0.45  0.43  0.50
# (rates over the 6-12 problems with a tightened plan: within sampling error of 1 - alpha.)
seed: 0
system:
  name: quadrotor
  dt: 0.01
  max_thrust_delta: 20.0
  max_torque: 4.0
  max_speed: 20.0
  max_angular_rate: 8.0
  noise_std: 1.0
  noise_clip: 3.0
  noise_draws_per_plan: 1
problems:
  horizon: 250
planner:
  name: rrt
  max_iterations: 75000
  goal_bias: 0.05
  hold_steps: [5, 50]
calibration:
  n_problems: 20
  plans_per_problem: 10
  # The paper's full-state score first (the default; reproduce reads it), then the named
  # improvement beside it: a time-normalized position score with a profile fitted on 30% of
  # the calibration problems (see the README's "Scores and their guarantees").
  score:
    - full-state
    - {name: time-normalized, norm: position, profile: fitted}
evaluation:
  n_problems: 20
  alphas: [0.7, 0.5, 0.3, 0.1]
  baseline: true
