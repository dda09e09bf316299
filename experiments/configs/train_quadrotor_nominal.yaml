# Training of the learned nominal model h_phi (paper Sec. V-A (ii)) for the paper-faithful
# quadrotor setting, experiments/configs/quadrotor.yaml (dt = 0.001 s); this config produced
# the checkpoint shipped as cct_drake/data/quadrotor_mlp_dt0.001.pt:
#   cct-drake train-nominal experiments/configs/train_quadrotor_nominal.yaml \
#       --out cct_drake/data/quadrotor_mlp_dt0.001.pt
# (seeded and single-threaded: a rerun reproduces every tensor bit for bit). A config that
# omits system.nominal_model gets the shipped checkpoint trained for its dynamics.
#
# A model must be retrained for each dt: its error per unit time does not shrink with dt (the
# increments shrink with it). Data: 40,000 trajectories of the noiseless dynamics, 25 steps
# each, from states uniform in the state bounds, each under one random control (hold_steps
# 50-500 exceeds the 25 steps: the RRT holds its controls at least that long); a trajectory
# ends where it leaves the bounds, 20% held out for validation.
# Network: 2 hidden tanh layers of 16 on (theta, v_x, v_y, omega, dT, tau). Why 16 and not the
# 32 of the dt = 0.01 model (train_quadrotor_nominal_dt0.01.yaml): at dt = 0.001 a plan is
# 2,500 steps and the RRT's time goes into the network's inference. Measured: this config
# with hidden [32, 32] and 80 epochs reached 0.21-0.39% held-out relative RMSE per coordinate,
# but its compiled step takes 1.05 us against this model's 0.79 us, and the RRT needed 11.8 s
# against 7.9 s for the first 20 test problems of quadrotor.yaml (python
# experiments/time_weight.py experiments/configs/quadrotor.yaml --weights 8
# [--nominal-model FILE]). The model error stays far below the disturbance's deviations
# either way (q at 1 - alpha = 0.3 is about 1).
# This config (120 epochs), measured: 85 s on one core; held-out relative RMSE 0.33 / 0.31 /
# 0.32 / 0.61 / 0.42 / 0.31 % (x, y, theta, v_x, v_y, omega) on 195k transitions.
seed: 0
system:
  # Must match the experiment configs' system section (checked when the model is loaded).
  dt: 0.001
  mass: 1.0
  gravity: 9.8
  inertia: 0.25
  max_thrust_delta: 20.0
  max_torque: 4.0
  max_speed: 20.0
  max_angular_rate: 8.0
  max_tilt: 1.5707963267948966
data:
  n_trajectories: 40000
  steps_per_trajectory: 25
  hold_steps: [50, 500]
  validation_fraction: 0.2
network:
  hidden: [16, 16]
  state_inputs: [2, 3, 4, 5]
training:
  epochs: 120
  batch_size: 1024
  learning_rate: 0.003
  final_learning_rate: 3.0e-5
