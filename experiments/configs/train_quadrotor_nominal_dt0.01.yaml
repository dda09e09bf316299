# Training of the quadrotor's learned nominal model h_phi (paper Sec. V-A (ii)); this config
# produced the checkpoint shipped as cct_drake/data/quadrotor_mlp.pt:
#   cct-drake train-nominal experiments/configs/train_quadrotor_nominal_dt0.01.yaml \
#       --out cct_drake/data/quadrotor_mlp.pt
# (under a minute on one core; seeded and single-threaded: a rerun reproduces every tensor of
# the shipped checkpoint bit for bit, measured).
#
# Dynamics: the setting of experiments/configs/quadrotor_dt0.01.yaml (dt = 0.01 s, see the comments
# there for why). Data: 20,000 trajectories of the noiseless dynamics, 100 steps (1 s) each,
# from states uniform in the state bounds under random controls held 5-50 steps (as the RRT
# does); a trajectory ends where it leaves the bounds (the planners never step from there),
# 20% of the trajectories held out for validation.
# Network: 2 hidden tanh layers of 32 on (theta, v_x, v_y, omega, dT, tau): the dynamics do not
# depend on the position, and 32 units keep one compiled RRT step around a microsecond.
# Measured: 42 s on one core; validation relative RMSE of the increments 0.29 / 0.29 / 0.31 /
# 0.44 / 0.56 / 0.29 % (x, y, theta, v_x, v_y, omega) on 165k held-out transitions. The model
# error matters little next to the disturbance: at an earlier candidate setting (|dT| <= 9.8,
# |v| <= 15, 10,000 trajectories, 40 epochs) the constant position score's q moved from 1.81 to
# 1.95 at 1 - alpha = 0.3 and from 3.89 to 4.1 at 0.9 against the analytic model.
seed: 0
system:
  # Must match the experiment configs' system section (checked when the model is loaded).
  dt: 0.01
  mass: 1.0
  gravity: 9.8
  inertia: 0.25
  max_thrust_delta: 20.0
  max_torque: 4.0
  max_speed: 20.0
  max_angular_rate: 8.0
  max_tilt: 1.5707963267948966
data:
  n_trajectories: 20000
  steps_per_trajectory: 100
  hold_steps: [5, 50]
  validation_fraction: 0.2
network:
  hidden: [32, 32]
  state_inputs: [2, 3, 4, 5]
training:
  epochs: 60
  batch_size: 1024
  learning_rate: 0.003
  final_learning_rate: 3.0e-5
