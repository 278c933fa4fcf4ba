!!python/object/apply:collections.OrderedDict
- - - env_kwargs
    - precision_weight: 1.0
  - - env_wrapper
    - - f3r_env.interfaces.SightRateCost:
          weight: 0.05
      - f3r_env.interfaces.FineSight:
          scale: 0.01
  - - learning_rate
    - lin_3e-4
  - - n_envs
    - 8
  - - n_steps
    - 256
  - - n_timesteps
    - 300000.0
  - - normalize
    - true
  - - policy
    - MlpPolicy
