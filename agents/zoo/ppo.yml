# RL Baselines3 Zoo hyperparameters for PPO on every registered vf-gym env.
#   python -m rl_zoo3.train --algo ppo --env vf_gym/HoldPitch-v0 --gym-packages vf_gym -conf agents/zoo/ppo.yml
# The values are those of agents/train_ppo.py's PPOConfig (the shipped policies' settings): 16 envs x 256
# steps per rollout, linear learning-rate decay, observation and reward normalisation, a 64-64 MLP and an
# initial action std of exp(-1.5) = 0.22.  rl_zoo3 builds its own DummyVecEnv of gym.make envs (slower than
# vf-gym's native vector env, same numbers).  tests/test_zoo.py checks that every registered id is here.
default: &default
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=True, clip_obs=10.0, gamma=0.98)"
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.5, net_arch=[64, 64])"

vf_gym/HoldPitch-v0:
  <<: *default

vf_gym/HoldPitchRandomFold-v0:
  <<: *default
  n_timesteps: !!float 2e6

vf_gym/HoldPitchTension-v0:
  <<: *default
  n_timesteps: !!float 3e6

vf_gym/FollowContour-v0:
  <<: *default
  n_timesteps: !!float 2e6

# the shipped policies of these two trained 1.5e6 steps (agents/README.md)
vf_gym/PitchLoudness-v0:
  <<: *default
  n_timesteps: !!float 1.5e6

vf_gym/SafePhonation-v0:
  <<: *default
  n_timesteps: !!float 1.5e6

vf_gym/HoldPitchRandomized-v0:
  <<: *default
  n_timesteps: !!float 2e6
