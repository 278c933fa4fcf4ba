# rl-baselines3-zoo (rl_zoo3) hyperparameters for the realistic camera arm, domain-randomised:
# every sensing and actuation imperfection drawn per episode (sensing "camera-randomised",
# actuation "realistic-randomised"), starts in view (<= 25 deg off axis, the realistic track's
# in-view starts). The policy commands joint rates, realised from the observation's own encoder
# rate estimates by agents.zoo.EncoderJointRateServo (the same servo agents.zoo.ZooAgent applies
# when it acts), so it reads the 17-value camera-sensor observation and nothing else.
#
#   python -m rl_zoo3.train --algo ppo --env Floating3RCamera-v0 --gym-packages f3r_env \
#       --conf-file hyperparams/realistic.yml --seed 1 --torch-threads 1 --vec-env dummy
#
# docs/reports/realistic_agent.md: the measurement that chose frame stacking over RecurrentPPO, the
# training times and the held-out results against the proportional baseline.
Floating3RCamera-v0:
  env_kwargs:
    sensing: camera-randomised
    actuation: realistic-randomised
    max_initial_pointing_error_deg: 25.0
    precision_weight: 1.0
  env_wrapper:
    - agents.zoo.EncoderJointRateServo:
        max_joint_rate: [0.5, 0.5, 0.5]
  frame_stack: 4
  normalize: true
  n_envs: 8
  n_steps: 256
  batch_size: 256
  policy: 'MlpPolicy'
  policy_kwargs: "dict(log_std_init=-1.0)"
  n_timesteps: !!float 2e5
