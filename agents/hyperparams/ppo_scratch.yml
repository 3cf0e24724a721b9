# A smac_gym training recipe (agents/train.py --hyperparams; see ppo.yml for the format):
# PPO from scratch, no imitation, the recipe before imitation replaced it (docs/training.md).
#   python agents/train.py --algo ppo --hyperparams agents/hyperparams/ppo_scratch.yml
algo: ppo
env_ids: [smac_gym/RockerBogie-v0, smac_gym/Crab-v0]
n_timesteps: 400000          # a 1M-step run (before zero_mean) peaked near 400k (docs/training.md)
n_envs: 2                     # one subprocess env per core of the 2-core reference machine
frame_stack: 2                # the model sees the last 2 observations (suspension rates)
env_kwargs:
  # one course drawn per episode from each env's seeded RNG
  terrain: [flat, step, hill, smooth_step, rocks, random]
  friction: high
residual:                     # the action corrects uniform speed: command = base + scale * action
  base: uniform
  scale: 0.5                  # fractions of omega_max: up to 2 rad/s either way
  deadband: 0.04              # |action| < 0.04 keeps the uniform speed (stiff servos fight)
  zero_mean: true             # each side's corrections sum to zero: speed is shared out among
                              # its wheels, never taken off the side (docs/training.md: "Why the step
                              # defeats PPO here"; chosen over zero_mean: false on seeds 100-119)
normalize:                    # SB3 VecNormalize
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  gamma: 0.95
policy: MlpPolicy
policy_kwargs:
  net_arch: {pi: [64, 64], vf: [64, 64]}
  activation_fn: tanh
  log_std_init: -3.0          # sigma 0.05 of the correction range (0.1 rad/s) to start with
algo_kwargs:
  n_steps: 1024               # per env: 2048 transitions per update
  batch_size: 256
  n_epochs: 10
  learning_rate: 2.0e-4
  target_kl: 0.02             # stop an update's epochs early past 1.5 x this: with sigma ~0.04
                              # the unconstrained updates clipped half the samples and the
                              # step-course slip jumped back above uniform's
  gamma: 0.95                 # slip and energy are paid at once: a short horizon (1 s)
  gae_lambda: 0.9
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
eval:                         # the evaluation callback: the paper's obstacles, fixed seeds
  courses: [[step, high], [hill, high], [smooth_step, high]]
  episodes: 2
  seed: 1000
  freq: 25000
checkpoint_freq: 100000
