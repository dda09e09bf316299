# The planar-quadrotor setting with dt = 0.01 s, the shipped quadrotor.yaml before the
# paper-faithful dt = 0.001 s setting replaced it (kept with its results; reproduce reads
# quadrotor.yaml). With this dt the paper's full-state score empties the tightened problems
# (planner success 0.03 -> 0, README), because the disturbance's deviation grows with sqrt(dt).
#
# The paper's planar-quadrotor setting (Sec. V-A (ii)): one stochastic true system, a learned
# nominal model, 100 calibration problems x 10 RRT plans each, 100 test problems,
# 1 - alpha in {0.3..0.9}, RRT with N = 75,000 iterations.
#
# Dynamics: the paper's m = 1, g = 9.8, I = 0.25 and disturbance (each component N(0, 1),
# clipped to [-3, 3], entering as an acceleration times dt, eq. quadrotor-dyn). The paper gives
# no dt, bounds or horizon; they are chosen so that open-loop plans stay short enough for the
# disturbance to leave usable tightened problems (why: cct_drake/dynamics/quadrotor.py):
#   dt = 0.01 s; |dT| <= 20 (total thrust -10..30, up to ~3 g); |tau| <= 4; |v_x|, |v_y| <= 20;
#   |omega| <= 8; |theta| <= pi/2; RRT controls held 5-50 steps (0.05-0.5 s); horizon
#   H = 250 steps = 2.5 s.
# Score: time-normalized position deviation, profile fitted on 30% of the calibration problems
# (the quantile uses the other 70%). Deviations grow like t^3 along a plan, so a constant radius
# is either useless late or far too large early: with the constant position score the start
# itself was not free after tightening on 9 of 20 quick test problems at q = 1.95, although the
# deviation at t = 0 is exactly 0. The fitted radii (paper-size run below) at 0.5 / 1 / 1.5 /
# 2 / 2.5 s: 0.08 / 0.46 / 1.13 / 2.42 / 3.71 at 1 - alpha = 0.3, 0.10 / 0.61 / 1.49 / 3.18 /
# 4.87 at 0.9.
# The nominal model is the checkpoint shipped in cct_drake/data (nominal_model omitted),
# trained by experiments/configs/train_quadrotor_nominal_dt0.01.yaml on these dynamics.
#
# Measurements that led here (quick sizes, seed 0, 2 shared cores). First the calibration only
# (cct_drake.workflows.calibration.calibrate_scores on quadrotor_quick.yaml with the system,
# horizon and hold_steps overridden; 10-20 problems x 5-10 plans, analytic nominal model unless
# stated): q of the constant position score at 1 - alpha = 0.3 / 0.5 / 0.9 (problems with plans)
#   dt 0.05, |v|<=5,  dT 5,   tau 2, H 10 s   : 131 / 183 / 282     (10/10; quadrotor_dt0.05.yaml)
#   dt 0.02, |v|<=10, dT 10,  tau 2, H 3 s    : 2.8 / 3.4 / 7.4     (10/10)
#   dt 0.02, |v|<=15, dT 15,  tau 4, H 2.5 s  : 1.6 / 2.2 / 5.1     (10/10)
#   dt 0.01, |v|<=10, dT 10,  tau 2, H 2.5 s  : 0.7 / 1.5 / 5.1     (7/10)
#   dt 0.01, |v|<=15, dT 9.8, tau 4, H 2.5 s  : 1.8 / 2.0 / 3.9     (20/20)
#     same, learned model at that setting     : 1.95 / 2.4 / 4.1    (19/20)
#   dt 0.01, |v|<=15, dT 9.8, tau 4, H 2 s    : 0.5 / 1.0 / 2.1     (14/20: too few solved)
# Then quick experiments (cct-drake experiment, 20 + 20 problems, time-normalized position
# score unless stated; analytic nominal model unless stated): planner success at
# 1 - alpha = 0.3 / 0.5 / 0.7 / 0.9, the RRT's plans of the nominal problem taking 2-2.5 s
#   |v|<=15, dT 9.8, H 2.5 s, constant position score, learned: 0.10 / 0.10 / 0 / 0
#   |v|<=15, dT 9.8, H 2.5 s, learned                         : 0.25 / 0.15 / 0.10 / 0
#   |v|<=15, dT 9.8, H 3.5 s, learned                         : 0.15 / 0.10 / 0 / 0
#   |v|<=15, dT 9.8, H 2.5 s, holds 10-100 steps              : 0.25 / 0.10 / 0.05 / 0.05
#   |v|<=15, dT 15,  H 2.5 s                                  : 0.60 / 0.35 / 0.35 / 0
#   |v|<=20, dT 20,  H 2 s                                    : 0.45 / 0.40 / 0.35 / 0.30
#   |v|<=20, dT 20,  H 2.5 s                                  : 0.55 / 0.50 / 0.30 / 0.40
#   |v|<=25, dT 30,  H 1.5 s                                  : 0.35 / 0.35 / 0.25 / 0.20
#   |v|<=20, dT 20,  H 2.5 s, learned (quadrotor_quick.yaml)  : 0.45 / 0.60 / 0.35 / 0.30
#     same, goal_bias 0.2                                     : 0.55 / 0.45 / 0.35 / 0.25
#     same, holds 5-25 steps                                  : 0.25 / 0.35 / 0.20 / 0.25
#   The chosen setting (quadrotor_quick.yaml, the 0.45 / 0.60 / ... row): q = 1.19 / 1.46 /
#   1.53 / 1.60, coverage 0.89 / 1 / 1 / 1, task completion 0.89 / 0.83 / 1 / 0.83, nominal
#   baseline 0.44 / 0.45 / 0.43 / 0.50 (on 9, 12, 7, 6 problems with a tightened plan).
# This config with the time-normalized score alone, measured before the RRT tested the goal at
# the end of each motion (the earlier goal_check: every-step rule; the README has this config's
# results with the current rule) (seed 0, one worker, 510 s on a shared 2-core machine):
#   cct-drake experiment experiments/configs/quadrotor_dt0.01.yaml --out runs/quadrotor --workers 1
#   1 - alpha          0.3   0.4   0.5   0.6   0.7   0.8   0.9
#   q                  0.84  0.88  0.93  0.96  1.02  1.04  1.10   (times the fitted profile)
#   planner success    0.45  0.44  0.35  0.28  0.28  0.22  0.24
#   coverage           0.84  0.95  0.97  1.00  0.93  1.00  1.00
#   task completion    0.93  0.82  0.91  0.93  0.86  0.91  0.92
#   nominal baseline   0.37  0.46  0.44  0.32  0.42  0.70  0.50   (same problems)
# The nominal RRT solves 86/100 untightened test problems; the true system completes 37% of
# those plans. Coverage and task completion are >= 1 - alpha at every level and above the
# baseline, but the task completion does not rise with 1 - alpha as in the paper (~80% -> 100%):
# already at 0.3 the successful tightened plans are the short ones, which rarely fail.
# The remaining limit is the planner: the RRT's random held controls reach the goal in ~2 s,
# where the radii are already 2-3, so 55-76% of the tightened problems are not solved within
# N (the paper reports a high planner success).
# RRT solve time (experiments/bench_quadrotor.py experiments/configs/quadrotor_dt0.01.yaml
# --problems 20, untightened, shared machine): learned model 17/20 solved, median 0.033 s,
# p90 0.39 s (median 3.6k iterations); analytic model median 0.018 s, p90 0.24 s;
# rrt+trajopt on the learned model median 0.29 s, p90 0.47 s.
#
seed: 0
system:
  name: quadrotor
  dt: 0.01
  mass: 1.0
  gravity: 9.8
  inertia: 0.25
  max_thrust_delta: 20.0
  max_torque: 4.0
  max_speed: 20.0
  max_angular_rate: 8.0
  max_tilt: 1.5707963267948966
  noise_std: 1.0
  noise_clip: 3.0
  noise_draws_per_plan: 1
problems:
  workspace: [0.0, 0.0, 25.0, 25.0]
  n_obstacles: 5
  obstacle_radius: [1.0, 3.0]
  goal_radius: 5.0
  min_goal_distance: 15.0
  horizon: 250
planner:
  name: rrt
  max_iterations: 75000
  goal_bias: 0.05
  hold_steps: [5, 50]
calibration:
  n_problems: 100
  plans_per_problem: 10
  # The paper's full-state score first (the default; reproduce reads it), then the named
  # improvement beside it: a time-normalized position score with a profile fitted on 30% of
  # the calibration problems (see the README's "Scores and their guarantees").
  score:
    - full-state
    - {name: time-normalized, norm: position, profile: fitted}
evaluation:
  n_problems: 100
  alphas: [0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
  baseline: true
