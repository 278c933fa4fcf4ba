# PPO hyperparameters for rl-baselines3-zoo (rl_zoo3), keyed by env id (the zoo's format):
#
#   python -m rl_zoo3.train --algo ppo --env Floating3R-v0 --gym-packages f3r_env \
#       --conf-file hyperparams/ppo.yml --num-threads 1
#
# Every key not set here is Stable-Baselines3's PPO default (gamma 0.99, gae_lambda 0.95, batch_size 64,
# n_epochs 10, clip_range 0.2, ent_coef 0, net_arch [64, 64], log_std_init 0). docs/reports/learning_v0.md
# holds the runs each v0 choice was measured by (one factor at a time, seeds.EVALUATION) and the
# results (three training seeds, seeds.HELD_OUT). env_kwargs and the env_wrapper shaping are for training:
# evaluate on the default task (scripts/learnability.py evaluate applies only the wrappers).

# The torque interface (the seed's, the default).
Floating3R-v0:
  env_wrapper:
    # Measured: it made PPO point finely at 300k steps (docs/reports/learning_v0.md).
    - f3r_env.interfaces.FineSight:
        scale: 0.01
  env_kwargs:
    precision_weight: 1.0       # the env's precision term (1 deg scale): a sharp reward below ~2 deg
    # Measured: with the env's reward alone PPO learned nothing in most runs of 200k steps (gamma, log_std_init,
    # n_steps, gSDE, normalization, in-view starts varied); with this cost on the image's motion every run
    # learned (docs/reports/learning_v0.md). The same term,
    # bit for bit, as the f3r_env.interfaces.SightRateCost(weight=0.05) wrapper the docs' runs were trained with.
    sight_rate_cost_weight: 0.05
  normalize: true               # zoo MuJoCo (observation and reward)
  n_envs: 8
  n_steps: 256                  # 8 x 256 = 2048 steps a rollout (sb3's 2048 x 8 gave 12 updates in 200k steps)
  learning_rate: lin_3e-4       # zoo (HalfCheetah, Ant); measured against a constant rate (seeds.EVALUATION)
  policy: 'MlpPolicy'
  n_timesteps: !!float 3e5

# The joint-rate interface (a joint servo in the env, f3r_env.interfaces.JointRateServo, at its default
# gains (1, 1, 0.2): PPO learned through them better than through stiffer servos, docs/reports/learning_v0.md).
Floating3RJointRate-v0:
  env_wrapper:
    # The servo damps the joints: SightRateCost is not needed here (measured with a stiff servo).
    - f3r_env.interfaces.FineSight:
        scale: 0.01
  env_kwargs:
    precision_weight: 1.0
  normalize: true
  n_envs: 8
  n_steps: 256
  learning_rate: lin_3e-4       # measured against a constant rate (stiff servo)
  policy: 'MlpPolicy'
  n_timesteps: !!float 3e5

# The v1 ids: their own reward and observation (f3r_env.V1_DEFAULTS) teach, so the recipe holds
# hyperparameters only (no env_wrapper, no env_kwargs). results/outside_clients.md: the held-out results.
Floating3R-v1: &v1
  normalize: true               # zoo MuJoCo (observation and reward)
  n_envs: 8
  n_steps: 256                  # 8 x 256 = 2048 steps a rollout
  learning_rate: lin_3e-4       # zoo (HalfCheetah, Ant)
  policy: 'MlpPolicy'
  n_timesteps: !!float 3e5

Floating3RJointRate-v1:
  <<: *v1
  # Observations only: reward normalization measured worse here (seeds.EVALUATION, 50 episodes, training seed 1,
  # 300k steps; results/zoo_recipe_tuning.json).
  normalize: "{'norm_obs': True, 'norm_reward': False}"

Floating3RCameraRate-v1: *v1
