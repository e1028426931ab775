# SAC hyperparameters for ECVTGear-v0, in the rl-baselines3-zoo layout (one top-level key per environment id).
# Read by agents.config.load_hyperparams (the safe reader of ppo.yml; see there). The algorithm is the
# `algo` key; the environment, split and domain randomisation are those of ppo.yml, so that the two learners
# meet the same task: train on the European cycles (WLTC 3b + NEDC, random 300 s segments, vehicle mass
# randomised), monitor on the whole NEDC, test on the US cycles.
#
# Sized for a 2-core machine: 4 envs step together (one gradient step per vector step, i.e. per 4
# transitions), 64 x 64 networks, one torch thread. gamma 0.9 as in ppo.yml (a horizon of about 10 s of
# 1 s control intervals: the ratio's dynamics act within a few seconds). Rewards are not normalised
# (SAC's temperature is learnt against the reward scale; per-step rewards are of order 1).
ECVTGear-v0:
  algo: SAC
  n_envs: 4
  n_timesteps: !!float 5e4
  policy: "MlpPolicy"
  learning_rate: !!float 1e-3
  buffer_size: 50000
  learning_starts: 2000
  batch_size: 256
  tau: 0.01
  gamma: 0.9
  train_freq: 1
  gradient_steps: 1
  ent_coef: "auto"
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.ReLU, log_std_init=-1.0)"
  env_kwargs:
    segment_s: 300
  env_variants:
    - {}
    - {}
    - {vehicle: {mass_kg: 2500}}
    - {vehicle: {mass_kg: 3500}}
  train_cycles: [wltc3b, nedc]
  eval_cycle: nedc
  eval_env_kwargs:
    segment_s: null
  eval_freq: 10000
  n_eval_episodes: 1
  checkpoint_freq: 10000
