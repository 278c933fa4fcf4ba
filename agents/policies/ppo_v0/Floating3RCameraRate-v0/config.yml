# Written by scripts/convert_ppo_v0.py from agents/policies/ppo_floating3r.zip and its record: the hyperparams entry that would train it with rl_zoo3.train (the observation wrappers: what the policy saw)
# The policy was trained by f3r_train (python train.py), not by rl_zoo3.train.
!!python/object/apply:collections.OrderedDict
- - - batch_size
    - 512
  - - clip_range
    - 0.2
  - - ent_coef
    - 0.0
  - - env_kwargs
    - max_camera_rate: 1.0
      precision_scale_deg: 1.0
      precision_weight: 1.0
  - - env_wrapper
    - - f3r_env.interfaces.FineSight:
          scale: 0.1
      - f3r_env.interfaces.KeepObservation:
          indices:
          - 0
          - 1
          - 2
          - 6
          - 7
          - 8
          - 9
          - 10
          - 11
          - 18
          - 19
  - - gae_lambda
    - 0.95
  - - gamma
    - 0.99
  - - learning_rate
    - lin_0.0003
  - - max_grad_norm
    - 0.5
  - - n_envs
    - 16
  - - n_epochs
    - 10
  - - n_steps
    - 128
  - - n_timesteps
    - 300000.0
  - - normalize
    - '{''norm_obs'': False, ''norm_reward'': True, ''clip_obs'': 10.0}'
  - - policy
    - agents.ppo_policy.CentredMlpPolicy
  - - policy_kwargs
    - 'dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh, log_std_init=-1.0,
      ortho_init=True, centre={0: 0.0, 1: 0.0, 2: 1.0, 9: 0.0, 10: 0.0})'
  - - vf_coef
    - 0.5
