"""The interface every wheel-speed policy offers: stable-baselines3's ``predict``.

A policy maps the environment's observation to an action (one speed command
per wheel, fractions of ω_max, in `smac_gym.rover.geometry.WHEEL_ORDER`)::

    action, state = policy.predict(observation, state=None, episode_start=None,
                                   deterministic=False)

so that one evaluation loop serves the classical policies and SB3 models alike.

Episodes.  Policies that remember (SMAC's map and belief, a learned policy's
frame stack) must be told where an episode begins: pass
``episode_start=True`` (or a one-element array, as SB3's vector envs give it)
with the first observation after every ``env.reset()``.  A policy's first call
always begins an episode.  Without ``episode_start`` a call continues the
episode in progress, so a caller that resets the env and does not say so gets a
policy that still believes it is on the previous course.

``state`` is SB3's recurrent state; the policies here keep their memory
themselves and hand ``state`` back unchanged.

Estimates.  A policy that estimates something the evaluation can score
(where its wheels are, the terrain's profile, the contact angles) may also
offer ``estimates()`` (`Estimating`), returning an `Estimates` of its belief
after the latest ``predict``; `smac_gym.evaluation` then reports the errors
against the ground truth.  SMAC and the contact-angle policy implement it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, cast, runtime_checkable

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # the policies need the env's type, not PyBullet at import
    from smac_gym.rover.env import RoverEnv


@runtime_checkable
class Policy(Protocol):
    """A wheel-speed policy (see the module docstring for the episode contract)."""

    def predict(
        self,
        observation: NDArray[np.float32],
        state: Any = None,
        episode_start: NDArray[np.bool_] | bool | None = None,
        deterministic: bool = False,
    ) -> tuple[NDArray[np.float32], Any]:
        """The action for ``observation`` and the (unchanged) ``state``."""
        ...


@dataclass(frozen=True)
class Estimates:
    """A policy's estimates after its latest ``predict`` (world frame, SI units); None: not
    estimated.  Arrays are the policy's copies."""

    wheel_centres: NDArray[np.float64] | None = None
    """(6, 2) x, z of each wheel centre, m, in `WHEEL_ORDER`."""
    profiles: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] | None = None
    """Per side, the estimated wheel-centre path (x, z), m."""
    beliefs: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] | None = None
    """Per side, a localization belief: (grid x in m, probabilities)."""
    contact_angles: NDArray[np.float64] | None = None
    """(6,) rad, each wheel's contact angle, in `WHEEL_ORDER`."""


@runtime_checkable
class Estimating(Protocol):
    """A policy that says what it estimates (optional, beside `Policy`)."""

    def estimates(self) -> Estimates:
        """Its estimates after the latest ``predict``."""
        ...


def starts_episode(episode_start: NDArray[np.bool_] | bool | None) -> bool:
    """Whether a ``predict`` call's ``episode_start`` says an episode begins."""
    return bool(np.any(episode_start)) if episode_start is not None else False


def check_raw_observation(env: gym.Env, reader: str) -> None:
    """Refuse an env whose wrappers change the observation that ``reader`` reads by name.

    SMAC reads the sensors by their place in ``env.unwrapped.obs_slices``; a
    wrapper that normalises, stacks or transforms the observation would hand
    it other numbers in those places, silently.  Wrappers that leave the
    observation as it is (``TimeLimit``, ``OrderEnforcing``,
    ``PassiveEnvChecker``, ``RecordEpisodeStatistics``, SB3's ``Monitor``,
    `smac_gym.wrappers.SMACInfo` and ``ResidualSpeedAction``) are fine.

    Raises:
        ValueError: naming the wrapper.
    """
    raw = env.unwrapped.observation_space
    layer = env
    while isinstance(layer, gym.Wrapper):
        if isinstance(layer, gym.ObservationWrapper) or layer.observation_space != raw:
            raise ValueError(f"{reader} reads the env's raw sensor readings, but the "
                             f"{type(layer).__name__} wrapper changes the observation; give it "
                             "the env without observation wrappers (SMACInfo or "
                             "ResidualSpeedAction can run SMAC inside a wrapped env)")
        layer = layer.env


def single_observation(observation: NDArray, shape: tuple[int, ...]) -> NDArray:
    """``observation`` as an array, checked to be one raw observation of ``shape``.

    Raises:
        ValueError: another shape (a batch, or a wrapper's observation).
    """
    observation = np.asarray(observation)
    if observation.shape != shape:
        raise ValueError(f"this policy drives one environment: pass one raw observation of "
                         f"shape {shape}, got {observation.shape}")
    return observation


def rover_env(env: gym.Env) -> RoverEnv:
    """The `RoverEnv` under ``env``'s wrappers, typed.

    Raises:
        TypeError: ``env`` is not a smac_gym rover env.
    """
    rover = env.unwrapped
    if not callable(getattr(rover, "ground_truth", None)) or not hasattr(rover, "geometry"):
        raise TypeError(f"a wheel-speed policy needs a smac_gym rover env (gym.make("
                        f"'smac_gym/RockerBogie-v0'), ...), got {type(rover).__name__}")
    return cast("RoverEnv", rover)


class HoldsEnv:
    """Mixin of a policy that holds its env: it cannot be pickled or copied, as the env holds a
    PyBullet world; a new one is made for a new env."""

    def __reduce_ex__(self, protocol: Any) -> Any:
        raise TypeError(f"a {type(self).__name__} holds its env (a PyBullet world) and cannot be "
                        "pickled or copied; make a new one for each env, e.g. "
                        "smac_gym.policies.make_policy(name, env)")
