# Written by scripts/convert_ppo_v0.py from agents/policies/ppo_floating3r.zip and its record: the rl_zoo3.train arguments of such a run
# The policy was trained by f3r_train (python train.py), not by rl_zoo3.train.
!!python/object/apply:collections.OrderedDict
- - - algo
    - ppo
  - - env
    - Floating3RCameraRate-v0
  - - env_kwargs
    - null
  - - eval_freq
    - -1
  - - gym_packages
    - - f3r_env
  - - n_timesteps
    - 300000
  - - num_threads
    - 1
  - - seed
    - 1
  - - vec_env
    - dummy
  - - verbose
    - 0
