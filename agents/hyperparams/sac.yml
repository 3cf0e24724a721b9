# A smac_gym training recipe for SAC (read by agents/train.py --algo sac; see ppo.yml).
# SAC makes one gradient step per env step: on 2 CPU cores expect a fraction of PPO's throughput.
algo: sac
env_ids: [smac_gym/RockerBogie-v0, smac_gym/Crab-v0]
n_timesteps: 300000
n_envs: 1
frame_stack: 1                # SB3's replay buffer stores unstacked observations (see train.py)
env_kwargs:
  terrain: [flat, step, hill, smooth_step, rocks, random]
  friction: high
residual:
  base: uniform
  scale: 0.5
  deadband: 0.04
normalize:
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
policy: MlpPolicy
policy_kwargs:
  net_arch: [256, 256]
  activation_fn: relu
  log_std_init: -2.0
algo_kwargs:
  learning_rate: 3.0e-4
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
eval:
  courses: [[step, high], [hill, high], [smooth_step, high]]
  episodes: 2
  seed: 1000
  freq: 20000
checkpoint_freq: 50000
