# SAC hyperparameters for rl-baselines3-zoo (rl_zoo3), keyed by env id (the zoo's format):
#
#   python -m rl_zoo3.train --algo sac --env Floating3R-v0 --gym-packages f3r_env \
#       --conf-file hyperparams/sac.yml --num-threads 1
#
# Every key not set here is Stable-Baselines3's SAC default (buffer 1e6, batch 256, gamma 0.99, tau 0.005,
# train_freq 1, gradient_steps 1, automatic entropy). learning_starts is the zoo's MuJoCo value; the
# smaller network ([64, 64] instead of [256, 256]) keeps a gradient step cheap on one CPU thread.
# The precision term and FineSight are the PPO entries' (hyperparams/ppo.yml), not tuned for SAC; no
# SightRateCost. Not a tuned recipe: at 5e4 steps it points coarsely only (docs/reports/learning_v0.md).

Floating3R-v0:
  env_wrapper:
    - f3r_env.interfaces.FineSight:
        scale: 0.01
  env_kwargs:
    precision_weight: 1.0
  policy: 'MlpPolicy'
  policy_kwargs: "dict(net_arch=[64, 64])"
  n_timesteps: !!float 5e4
  learning_starts: 10000

Floating3RJointRate-v0:
  env_wrapper:
    - f3r_env.interfaces.FineSight:
        scale: 0.01
  env_kwargs:
    precision_weight: 1.0
  policy: 'MlpPolicy'
  policy_kwargs: "dict(net_arch=[64, 64])"
  n_timesteps: !!float 5e4
  learning_starts: 10000

# The v1 ids: hyperparameters only (their reward and observation are the env's, f3r_env.V1_DEFAULTS).
Floating3R-v1: &v1
  policy: 'MlpPolicy'
  policy_kwargs: "dict(net_arch=[64, 64])"
  n_timesteps: !!float 1e5
  learning_starts: 10000

Floating3RJointRate-v1: *v1

Floating3RCameraRate-v1: *v1
