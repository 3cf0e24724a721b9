"""The SMAC figure of docs/smac.md: profiled vs true wheel-centre path on the paper's obstacles.

    python baselines/smac_figure.py --out docs/smac_profile.png

One traverse per course (seed 0, default sensor noise, high friction) with
`SMACPolicy`; each panel shows the true wheel-centre path of the left wheels,
SMAC's profile of it, and the ground.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import smac_gym  # noqa: E402, F401  (registers the environments)
from smac_gym.policies import SMACPolicy  # noqa: E402

COURSES = ("step", "hill", "smooth_step")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("runs/smac_profile.png"),
                        help="output PNG")
    parser.add_argument("--seed", type=int, default=0, help="episode seed")
    args = parser.parse_args(argv)
    fig, axes = plt.subplots(1, len(COURSES), figsize=(13, 3.4), sharey=True)
    for ax, course in zip(axes, COURSES, strict=True):
        env = gym.make("smac_gym/RockerBogie-v0", terrain=course)
        rover = env.unwrapped
        policy = SMACPolicy(env)
        observation, _ = env.reset(seed=args.seed)
        while True:
            observation, _, terminated, truncated, _ = env.step(policy.predict(observation)[0])
            if terminated or truncated:
                break
        x, z = policy.estimated_profile("left")
        true_x, true_z = rover.terrain.wheel_centre_path(rover.geometry.wheel_radius, "left")
        keep = (true_x > x[0]) & (true_x < x[-1])
        ax.fill_between(rover.terrain.x, -0.01, rover.terrain.z_left, color="0.85",
                        label="ground")
        ax.plot(true_x[keep], true_z[keep], color="k", lw=2, label="true wheel-centre path")
        ax.plot(x, z, color="tab:orange", lw=1.5, ls="--", label="SMAC profile")
        ax.set_xlim(0.4, x[-1])
        ax.set_title(course)
        ax.set_xlabel("x (m)")
        env.close()
    axes[0].set_ylabel("z (m)")
    axes[0].set_ylim(-0.01, 0.2)
    axes[0].legend(loc="upper left", fontsize=8)
    fig.suptitle("SMAC's terrain profile (left side) from IMU pitch, suspension angles and "
                 "encoders — one traverse, default sensor noise")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
