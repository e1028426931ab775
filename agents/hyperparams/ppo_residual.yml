# Residual PPO for ECVTGear-v0: ppo.yml's hyperparameters, with the policy's action a in [-1, 1] moving the
# efficiency rule's ratio by residual_span * a (agents/residual.py: residual reinforcement learning, the zero
# action is the rule). Same training split as ppo.yml: the European cycles with heavier vehicle variants;
# the US cycles stay unseen.
ECVTGear-v0:
  n_envs: 4
  n_timesteps: !!float 2.5e5
  residual_span: 0.5           # ratio correction at a = +-1 (the variator range is 0.5 .. 2.5)
  policy: "MlpPolicy"
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.9
  gae_lambda: 0.9
  learning_rate: lin_1e-3
  ent_coef: 0.0
  clip_range: 0.2
  vf_coef: 0.5
  max_grad_norm: 0.5
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-1.0)"
  env_kwargs:
    segment_s: 300
  # domain randomisation: env i of the vector env uses env_variants[i % 4] (merged over env_kwargs). Heavier
  # vehicles on the European cycles reach the wheel-torque range of aggressive driving (WLTC 3b at 3500 kg:
  # 0.58 of the torque scale; US06 at the nominal 1550 kg: 0.57) without showing the agent a US cycle.
  env_variants:
    - {}
    - {}
    - {vehicle: {mass_kg: 2500}}
    - {vehicle: {mass_kg: 3500}}
  # ecvt-gym extensions to the zoo layout
  train_cycles: [wltc3b, nedc]  # the env draws one per episode (seeded)
  eval_cycle: nedc              # EvalCallback cycle (whole cycle); the US cycles stay unseen
  eval_env_kwargs:
    segment_s: null
  eval_freq: 20000              # timesteps between evaluations (all envs together)
  n_eval_episodes: 1
  checkpoint_freq: 20000        # timesteps between checkpoints (all envs together)
