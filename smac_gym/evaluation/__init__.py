"""Evaluation: episodes, metrics, summary tables and the paper's figures.

- `smac_gym.evaluation.episode`: `run_episode` (one seeded episode's metrics) and `Trace`;
- `smac_gym.evaluation.metrics`: slip and energy per metre, cost of transport, sinkage, time
  to goal, RMSEs, CIs;
- `smac_gym.evaluation.summary`: `evaluate` (a policy on a course over seeds) and
  `format_table`;
- `smac_gym.evaluation.plots`: the figures (matplotlib, headless);
- `smac_gym.evaluation.docs`: the committed tables of ``README.md`` and ``docs/``,
  embedded from their run folders.

The command line is ``baselines/evaluate.py``.
"""

from smac_gym.evaluation.episode import Trace, run_episode
from smac_gym.evaluation.summary import (
    DEFAULT_SUITE,
    INDOOR_SUITE,
    METRICS,
    PAPER_SUITE,
    POOL_SUITE,
    ROVERS,
    evaluate,
    format_table,
)

__all__ = ["DEFAULT_SUITE", "INDOOR_SUITE", "METRICS", "PAPER_SUITE", "POOL_SUITE", "ROVERS",
           "Trace", "evaluate", "format_table", "run_episode"]
