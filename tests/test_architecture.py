"""The package's import rules: which subpackage may use which, and where torch and SB3 live.

The rules (``docs/`` and the README's layout describe the subpackages):

- `smac_gym.rover` (the env and its world) uses nothing else of the package;
- `smac_gym.smac` (estimator, controller) reads the rover's geometry and nothing
  else: no PyBullet, no env;
- `smac_gym.policies` uses the rover and SMAC; it reaches `smac_gym.rl` only
  inside a function, to load a trained model;
- `smac_gym.evaluation` uses the rover, SMAC and the policies;
- `smac_gym.rl` (training) is the only subpackage that imports torch,
  stable-baselines3 or PyYAML;
- no part of the package imports Ray (``baselines/evaluate.py --backend ray`` does).
"""

import ast
import subprocess
import sys
import textwrap

import pytest

from tests.helpers import ROOT, SHIPPED

PACKAGE = ROOT / "smac_gym"
#: The package's parts and the parts each may import (at module level or anywhere).
ALLOWED = {
    "rover": {"rover"},
    "smac": {"smac", "rover.geometry"},
    "traction": {"traction", "rover.geometry", "smac.kinematics"},
    "policies": {"policies", "smac", "rover", "traction"},
    "wrappers": {"wrappers", "policies", "rover"},
    "evaluation": {"evaluation", "policies", "smac", "rover"},
    "bench": {"bench", "policies", "rover"},
    "soak": {"soak", "policies", "rover"},
    "single_wheel": {"single_wheel", "rover", "evaluation.plots", "evaluation.docs"},
    "rl": {"rl", "evaluation", "policies", "smac", "rover", "wrappers"},
}
#: Imports allowed inside a function only: (importing part, imported part).
LAZY = {("policies.learned", "rl")}
#: Third-party modules and the parts that may import them.
THIRD_PARTY = {
    "torch": {"rl"}, "stable_baselines3": {"rl"}, "yaml": {"rl"}, "tensorboard": {"rl"},
    "pybullet": {"rover.sim", "rover.rig", "rover.world", "rover.soil_coupling"},
    "pybullet_utils": {"rover.sim", "rover.rig", "rover.world"},
    "matplotlib": {"evaluation.plots"}, "ray": set(),  # Ray: baselines/ only, never the package
}
RL_BLOCKED = ("torch", "stable_baselines3", "yaml")


def modules():
    """(dotted name below smac_gym, path) of every module of the package."""
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "__init__" else parts
        yield ".".join(parts), path


def imports(path):
    """(imported module, inside a function) for every import statement of a file."""
    tree = ast.parse(path.read_text())
    nested = {id(n) for f in ast.walk(tree)
              if isinstance(f, ast.FunctionDef | ast.AsyncFunctionDef)
              for n in ast.walk(f) if n is not f}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        else:
            continue
        for name in names:
            yield name, id(node) in nested


def within(part, allowed):
    """Whether the dotted ``part`` is one of ``allowed`` or below one of them."""
    return any(part == a or part.startswith(a + ".") for a in allowed)


def test_subpackages_import_only_what_their_layer_allows():
    broken = []
    for name, path in modules():
        if not name:
            continue  # smac_gym/__init__.py: registration and re-exports of the rover's names
        top = name.split(".")[0]
        for imported, lazy in imports(path):
            if imported.startswith("smac_gym."):
                target = imported.removeprefix("smac_gym.")
                if within(target, ALLOWED[top]):
                    continue
                if lazy and any(within(name, [a]) and within(target, [b]) for a, b in LAZY):
                    continue
                broken.append(f"smac_gym.{name} imports {imported}")
            else:
                root = imported.split(".")[0]
                if root in THIRD_PARTY and not within(name, THIRD_PARTY[root]):
                    broken.append(f"smac_gym.{name} imports {imported}")
    assert not broken, "import rules broken:\n" + "\n".join(broken)


@pytest.mark.integration
def test_the_core_runs_without_torch_sb3_and_yaml():
    """With torch, stable-baselines3 and PyYAML made unimportable: every module outside
    smac_gym.rl imports, the classical policies drive, and a learned one says what to install."""
    script = textwrap.dedent(f"""
        import sys
        for name in {RL_BLOCKED!r}:
            sys.modules[name] = None  # import fails, as if not installed
        import importlib, pkgutil
        import gymnasium as gym
        import smac_gym
        names = [m.name for m in pkgutil.walk_packages(smac_gym.__path__, "smac_gym.")
                 if not m.name.startswith("smac_gym.rl")]
        for name in names:
            importlib.import_module(name)
        from smac_gym.evaluation import evaluate
        for policy in ("uniform", "smac", "oracle"):
            row, _ = evaluate(policy, "hill", "high", episodes=1)
            assert row["success_rate"] == 1.0, row
        from smac_gym.policies import make_policy
        env = gym.make("smac_gym/RockerBogie-v0")
        try:
            make_policy("ppo", env, {str(SHIPPED)!r})
        except ModuleNotFoundError as error:
            print(error)
        print(len(names), "modules")
    """)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            timeout=300, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert 'pip install torch==2.13.0 && pip install -e ".[rl]"' in result.stdout
    assert "modules" in result.stdout


def test_the_public_imports_of_the_readme_keep_working():
    import gymnasium as gym

    import smac_gym
    from smac_gym import GROUND_PRESETS, PRESETS, WHEEL_ORDER, Ground, RoverGeometry, Terrain
    from smac_gym.evaluation import evaluate, run_episode
    from smac_gym.policies import (
        LearnedPolicy,
        OracleSpeedPolicy,
        Policy,
        SMACPolicy,
        UniformSpeedPolicy,
        make_policy,
    )
    from smac_gym.wrappers import ResidualSpeedAction, SMACInfo

    assert {"smac_gym/RockerBogie-v0", "smac_gym/Crab-v0"} <= set(gym.registry)
    assert "step" in PRESETS and "sand" in GROUND_PRESETS and len(WHEEL_ORDER) == 6
    assert all(callable(x) for x in (Ground, RoverGeometry, Terrain, evaluate, run_episode,
                                     LearnedPolicy, OracleSpeedPolicy, SMACPolicy,
                                     UniformSpeedPolicy, make_policy, ResidualSpeedAction,
                                     SMACInfo))
    assert issubclass(SMACPolicy, Policy) and smac_gym.__version__
