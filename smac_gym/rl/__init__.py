"""Training learned wheel-speed policies with stable-baselines3: the ``rl`` extra.

The only subpackage that imports torch, stable-baselines3 and PyYAML
(``pip install torch==2.13.0 && pip install -e ".[rl]"``).

- `smac_gym.rl.training`: recipes, the training vector env, the evaluation callback and the
  critic warm-up (``agents/train.py`` runs them);
- `smac_gym.rl.rollouts`: PPO's rollouts collected in the env processes (`RolloutPPO`);
- `smac_gym.rl.imitation`: DAgger from a privileged teacher into the policy's actor;
- `smac_gym.rl.models`: the SB3 algorithm classes and a model folder's files.
"""
