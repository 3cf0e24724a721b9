"""Imitation of a privileged teacher (DAgger), the start of a learned wheel-speed policy.

The student is the actor of an SB3 policy: it sees what the trained model will
see, the environment's sensor readings, normalised and frame-stacked
(`smac_gym.policies.learned.LearnedPolicy`).  The teacher is a classical policy that may
know more: ``oracle`` (`smac_gym.policies.OracleSpeedPolicy`, SMAC's controller
fed the true terrain and the true wheel positions) or ``smac`` (the estimator
and controller from the same sensor readings).  The teacher only labels states;
the trained student never asks it for anything.

DAgger (Ross, Gordon & Bagnell, 2011, "A reduction of imitation learning and
structured prediction to no-regret online learning"):

1. iteration 0: the teacher drives; every visited state is kept with the
   teacher's action (the observation statistics are taken from these states);
2. iteration k ≥ 1: the student drives (deterministic actions) and the teacher
   labels the states the student visits, where its own mistakes took it;
3. after each iteration the actor's mean is fitted to all the labels so far
   (mean squared error, Adam).

The observation statistics (iteration 0's states) are then held fixed
(`FixedRunningMeanStd`): reinforcement learning that goes on from the student
sees the inputs it was fitted on (with SB3's running statistics the inputs
drift under the fitted actor; ``docs/training.md``).

Labels are in the student's action units: with a residual action
(`smac_gym.wrappers.ResidualSpeedAction`), the correction that makes
`residual_command` give the teacher's command (`residual_target`).

Requires the ``rl`` extra (torch; the policy is an SB3 ``ActorCriticPolicy``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from numpy.typing import NDArray
from stable_baselines3.common.running_mean_std import RunningMeanStd

from smac_gym.policies.classical import OracleSpeedPolicy, SMACPolicy
from smac_gym.policies.learned import LearnedPolicy, ObservationNormalizer, ObservationStack

#: Teachers a student may imitate.
TEACHERS = {"oracle": OracleSpeedPolicy, "smac": SMACPolicy}


def residual_target(teacher: NDArray, base: NDArray, scale: float,
                    deadband: float = 0.0) -> NDArray[np.float32]:
    """The residual action ``r`` with ``residual_command(base, r, scale, deadband) ≈ teacher``.

    Inverts ``base + scale · c`` and the dead-band's ``c = sign(r) · max(|r| − d, 0) / (1 − d)``:
    ``r = sign(c) · (|c| · (1 − d) + d)``, and ``r = 0`` where the teacher's command
    is the base's to within 10⁻³ of the range (inside the dead-band either way).
    Corrections beyond the range saturate at ±1.  Commands in the env's action
    units (fractions of ω_max).
    """
    c = np.clip((np.asarray(teacher) - np.asarray(base)) / scale, -1.0, 1.0)
    r = np.sign(c) * (np.abs(c) * (1.0 - deadband) + deadband)
    return np.where(np.abs(c) > 1e-3, r, 0.0).astype(np.float32)


class FixedRunningMeanStd(RunningMeanStd):
    """SB3's running mean and variance, held at their values: updates are ignored."""

    def __init__(self, mean: NDArray, var: NDArray, count: float) -> None:
        super().__init__(shape=np.shape(mean))
        self.mean = np.asarray(mean, dtype=np.float64).copy()
        self.var = np.asarray(var, dtype=np.float64).copy()
        self.count = float(count)

    def update_from_moments(self, batch_mean: NDArray, batch_var: NDArray,
                            batch_count: float) -> None:
        """Nothing: the statistics stay as they are."""


@dataclass
class ImitationData:
    """Labelled states: the student's inputs and the teacher's actions in its units."""

    inputs: list[NDArray[np.float32]] = field(default_factory=list)
    targets: list[NDArray[np.float32]] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.inputs)


@dataclass
class _Episode:
    """One imitation episode: what was observed, what the student saw, the teacher's labels."""

    observations: list[NDArray] = field(default_factory=list)
    inputs: list[NDArray[np.float32]] = field(default_factory=list)
    labels: list[NDArray[np.float32]] = field(default_factory=list)
    total: float = 0.0


def _episode(env: gym.Env, seed: int, student: LearnedPolicy, teacher: Any, drive: str,
             label: Callable[[NDArray, NDArray], NDArray]) -> _Episode:
    """Play one episode, ``drive`` ("teacher" or "student") acting, the teacher labelling."""
    observation, _ = env.reset(seed=seed)
    episode, start = _Episode(), True
    while True:
        episode_start = np.array([start])
        # the student predicts whoever drives: its stack and base policy follow the episode
        action, _ = student.predict(observation, episode_start=episode_start)
        wanted, _ = teacher.predict(observation, episode_start=episode_start)
        episode.observations.append(np.asarray(observation, dtype=np.float64))
        episode.inputs.append(student.model_input)
        episode.labels.append(label(np.asarray(wanted), student.base_action))
        observation, reward, terminated, truncated, _ = env.step(
            action if drive == "student" else wanted)
        episode.total += float(reward)
        start = False
        if terminated or truncated:
            return episode


def actor_layers(policy: Any) -> list[torch.nn.Parameter]:
    """The parameters of an SB3 ``ActorCriticPolicy``'s actor: its own MLP and the action head
    (not the exploration σ, not the shared or critic layers)."""
    return [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters()]


def fit_actor(policy: Any, data: ImitationData, epochs: int, learning_rate: float,
              batch_size: int, seed: int) -> float:
    """Fit the actor's mean action to the labels (MSE, Adam); returns the last epoch's loss.

    Only the actor's layers change (``mlp_extractor.policy_net`` and
    ``action_net``): the critic and the exploration σ are left as they are.
    """
    inputs = torch.as_tensor(np.array(data.inputs))
    targets = torch.as_tensor(np.array(data.targets))
    optimizer = torch.optim.Adam(actor_layers(policy), lr=learning_rate)
    generator = torch.Generator().manual_seed(seed)
    loss_sum = 0.0
    for _ in range(epochs):
        loss_sum = 0.0
        for batch in torch.randperm(len(inputs), generator=generator).split(batch_size):
            mean = policy.get_distribution(inputs[batch]).distribution.mean
            loss = ((mean - targets[batch]) ** 2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            loss_sum += loss.item() * len(batch)
    return loss_sum / len(inputs)


def imitate(model: Any, env: gym.Env, teacher: str, frame_stack: int,
            residual: dict[str, Any] | None, iterations: int = 4, episodes: int = 30,
            epochs: int = 30, learning_rate: float = 1e-3, batch_size: int = 256,
            seed: int = 5000, verbose: int = 0) -> list[dict[str, Any]]:
    """DAgger from ``teacher`` into ``model``'s actor (see the module docstring).

    Args:
        model: an SB3 PPO model (its policy's actor is trained in place).
        env: a rover environment without wrappers that change the action (the
            student's corrections are applied here, as `LearnedPolicy` does).
        teacher: a name in `TEACHERS`.
        frame_stack: the observations the model sees at once.
        residual: `smac_gym.wrappers.ResidualSpeedAction`'s keyword arguments the
            model is trained under, or None (the model commands the speeds).
            ``symmetric`` and ``zero_mean`` corrections cannot express every
            teacher command and are refused.
        iterations: DAgger iterations (the first driven by the teacher).
        episodes: episodes per iteration, seeds ``seed, seed + 1, …`` in turn.
        epochs, learning_rate, batch_size: the actor's fit after each iteration.
        seed: first episode seed (and the fit's shuffling seed).
        verbose: 1 prints one line per iteration.

    The observation statistics are those of iteration 0's states (the
    teacher's); the model's ``VecNormalize`` gets them as a
    `FixedRunningMeanStd`, so that training goes on from the inputs the actor
    was fitted on.

    Returns:
        One record per iteration: who drove, ``samples`` so far, the fit's
        ``loss``, the mean ``return`` of the episodes driven, ``seconds``.
    """
    if teacher not in TEACHERS:
        raise ValueError(f"unknown teacher {teacher!r}; valid: {', '.join(TEACHERS)}")
    if iterations < 1 or episodes < 1:
        raise ValueError("iterations and episodes must be at least 1")
    residual = dict(residual or {})
    if residual.get("symmetric") or residual.get("zero_mean"):
        raise ValueError("imitation needs per-wheel corrections: symmetric and zero_mean "
                         "cannot express every teacher command")
    if residual:
        scale, deadband = residual["scale"], residual.get("deadband", 0.0)

        def label(wanted: NDArray, base: NDArray) -> NDArray:
            return residual_target(wanted, base, scale, deadband)
    else:
        def label(wanted: NDArray, base: NDArray) -> NDArray:
            return wanted.astype(np.float32)

    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is None or not vec_normalize.norm_obs:
        raise ValueError("imitation needs a model trained on VecNormalize(norm_obs=True)")
    dim = env.observation_space.shape[0]  # type: ignore[index]
    provisional = ObservationNormalizer(np.zeros(dim), np.ones(dim), np.inf, 0.0)
    student = LearnedPolicy(env, model, provisional, frame_stack, residual or None)
    guide = TEACHERS[teacher](env)
    data, history, next_seed = ImitationData(), [], seed
    for iteration in range(iterations):
        started = time.perf_counter()
        drive = "teacher" if iteration == 0 else "student"
        played = [_episode(env, next_seed + k, student, guide, drive, label)
                  for k in range(episodes)]
        next_seed += episodes
        if iteration == 0:
            # the observation statistics of the teacher's states; the student's inputs from them
            states = np.concatenate([e.observations for e in played])
            vec_normalize.obs_rms = FixedRunningMeanStd(states.mean(0), states.var(0),
                                                        len(states))
            student.normalizer = ObservationNormalizer.from_vec_normalize(vec_normalize)
            for e in played:
                e.inputs = _stacked(e.observations, student.normalizer, dim, frame_stack)
        for e in played:
            data.inputs += e.inputs
            data.targets += e.labels
        loss = fit_actor(model.policy, data, epochs, learning_rate, batch_size, seed + iteration)
        mean_return = float(np.mean([e.total for e in played]))
        history.append({"iteration": iteration, "driver": drive, "samples": len(data),
                        "loss": loss, "return": mean_return,
                        "seconds": round(time.perf_counter() - started, 1)})
        if verbose:
            print(f"imitation {iteration}: {drive} drove, mean return {mean_return:.2f}, "
                  f"{len(data)} samples, loss {loss:.5f}")
    return history


def _stacked(observations: list[NDArray], normalizer: ObservationNormalizer, dim: int,
             frame_stack: int) -> list[NDArray[np.float32]]:
    """One episode's raw observations as the student's inputs (normalised, stacked)."""
    stack = ObservationStack(dim, frame_stack)
    return [stack.push(normalizer(observation)).copy() for observation in observations]
