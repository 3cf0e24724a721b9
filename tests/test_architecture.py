"""The package's import rules: which subpackage may use which, and where the heavy
dependencies live.

The rules are import-linter contracts in ``pyproject.toml`` (``[tool.importlinter]``),
checked on grimp's graph of every import of the package, indirect ones included and
relative or ``from smac_gym import x`` imports resolved:

- layers, top to bottom: `smac_gym.rl`, `single_wheel`, `bench`, `soak`; `evaluation`;
  `wrappers`; `policies`; `smac` and `traction` (independent of each other); `rover`
  (the env and its world) at the bottom, importing nothing above it;
- torch, stable-baselines3, PyYAML and tensorboard in `smac_gym.rl` only (a learned
  policy reaches it inside a function, to load a model); no PyBullet under `smac` or
  `traction`; Ray nowhere in the package; numba in `smac_gym.rover.jit` only; PyBullet
  in the modules that build and step the world; matplotlib in `evaluation.plots`.

A graph cannot see an import made by a call (``importlib.import_module``,
``__import__``): those are refused outright.  ``python -m tests.test_architecture``
prints the graph between the subpackages.
"""

import ast
import shutil
import subprocess
import sys
import textwrap

import pytest

from tests.helpers import ROOT, SHIPPED

PACKAGE = ROOT / "smac_gym"
#: What importing a part must not load (in a fresh process).
NOT_LOADED = {
    "smac_gym.rover": ("torch", "stable_baselines3", "numba", "ray", "yaml"),
    "smac_gym.smac": ("pybullet", "torch", "numba", "ray"),
    "smac_gym.policies": ("torch", "stable_baselines3", "numba", "ray", "pybullet"),
}
RL_BLOCKED = ("torch", "stable_baselines3", "yaml")
#: The import a contract ignores, which must stay inside a function.
LAZY = ("policies/learned.py", "smac_gym.rl")


def lint(root):
    """import-linter on the package under ``root`` (its pyproject.toml): (exit code, output)."""
    result = subprocess.run(
        [sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command;"
         " sys.exit(lint_imports_command())", "--no-cache"],
        capture_output=True, text=True, cwd=root, timeout=120,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "HOME": str(root)})
    return result.returncode, result.stdout + result.stderr


def dynamic_imports(package):
    """``file:line`` of every import made by a call in the package's modules."""
    found = []
    for path in sorted(package.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call):
                name = ast.unparse(node.func)
                if name in ("__import__", "import_module", "importlib.import_module",
                            "importlib.__import__"):
                    found.append(f"{path.relative_to(package.parent)}:{node.lineno}")
    return found


def test_the_import_contracts_hold():
    code, output = lint(ROOT)
    assert code == 0, output
    assert "0 broken" in output


def test_no_import_is_made_by_a_call():
    assert dynamic_imports(PACKAGE) == []


def test_the_ignored_import_of_rl_is_made_inside_a_function():
    path, module = LAZY
    tree = ast.parse((PACKAGE / path).read_text())
    inside = {id(n) for f in ast.walk(tree) if isinstance(f, ast.FunctionDef)
              for n in ast.walk(f)}
    imports = [n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
               and (n.module or "").startswith(module)]
    assert imports and all(id(n) in inside for n in imports)


@pytest.mark.parametrize("part", sorted(NOT_LOADED))
def test_importing_a_part_loads_none_of_the_heavy_dependencies(part):
    script = (f"import sys, {part}; print(sorted(m for m in {NOT_LOADED[part]!r} "
              "if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            cwd=ROOT, timeout=120, check=True)
    assert result.stdout.strip() == "[]", f"importing {part} loads {result.stdout.strip()}"


#: Imports that break the rules in ways a check of direct, absolute imports misses:
#: (file, line appended, the contract that must break: its name in pyproject.toml).
EVASIONS = [
    ("traction/controller.py", "from .. import policies",
     "Layers: rover at the bottom, then SMAC and traction, policies, wrappers, evaluation"),
    ("rover/terrain.py", "from smac_gym import policies",
     "Layers: rover at the bottom, then SMAC and traction, policies, wrappers, evaluation"),
    ("rover/terrain.py", "import importlib; importlib.import_module('smac_gym.policies')",
     "call"),
    ("traction/estimator.py", "import numba", "numba: smac_gym.rover.jit only"),
    ("smac/terrain_profile.py", "import smac_gym.rover.world",
     "SMAC and traction control: no PyBullet, not even indirectly"),
]


@pytest.mark.parametrize("path, line, caught_by", EVASIONS,
                         ids=["relative", "from-package", "importlib", "numba", "indirect"])
def test_each_known_evasion_is_caught(tmp_path, path, line, caught_by):
    shutil.copytree(PACKAGE, tmp_path / "smac_gym",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    target = tmp_path / "smac_gym" / path
    target.write_text(target.read_text() + "\n" + line + "\n")
    if caught_by == "call":
        assert dynamic_imports(tmp_path / "smac_gym") == [f"smac_gym/{path}:" + str(
            len(target.read_text().splitlines()))]
        return
    code, output = lint(tmp_path)
    assert code != 0, output
    text = " ".join(output.split())  # import-linter wraps long contract names
    assert f"{caught_by} BROKEN" in text, output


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
                 if not m.name.startswith("smac_gym.rl")
                 and not m.name.endswith(".__main__")]  # a __main__ runs when imported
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


def subpackage_graph():
    """{part: the parts it imports}, for the package's subpackages and top-level modules."""
    import grimp

    graph = grimp.build_graph("smac_gym")
    parts = sorted({m.split(".")[1] for m in graph.modules if m.count(".") >= 1})
    edges = {}
    for part in parts:
        imported = set()
        for module in graph.find_descendants(f"smac_gym.{part}") | {f"smac_gym.{part}"}:
            for target in graph.find_modules_directly_imported_by(module):
                if target.startswith("smac_gym.") and target.split(".")[1] != part:
                    imported.add(target.split(".")[1])
        edges[part] = sorted(imported)
    return edges


if __name__ == "__main__":
    for part, imported in sorted(subpackage_graph().items(), key=lambda kv: len(kv[1])):
        names = [f"{name} (inside a function)" if (part, name) == ("policies", "rl") else name
                 for name in imported]
        print(f"smac_gym.{part:<13} imports {', '.join(names) or '(nothing of the package)'}")
