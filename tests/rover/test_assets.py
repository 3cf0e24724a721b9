import os
import site
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from smac_gym.rover.assets import ENV_VAR, candidate_urdf_dirs, urdf_path

REPO = Path(__file__).resolve().parents[2]


def test_finds_the_shipped_model():
    path = urdf_path("rocker_bogie")
    assert path.is_file() and path.name == "rocker_bogie.urdf"
    assert urdf_path("rocker_bogie.urdf") == path


def test_environment_variable_comes_first(tmp_path, monkeypatch):
    (tmp_path / "rocker_bogie.urdf").write_text("<robot/>")
    monkeypatch.setenv(ENV_VAR, str(tmp_path))
    assert candidate_urdf_dirs()[0] == tmp_path
    assert urdf_path("rocker_bogie") == tmp_path / "rocker_bogie.urdf"


def test_installed_data_dir_is_searched(tmp_path):
    share = tmp_path / "share" / "smac_gym" / "urdf"
    share.mkdir(parents=True)
    (share / "rover.urdf").write_text("<robot/>")
    assert urdf_path("rover", search=[tmp_path / "nothing", share]) == share / "rover.urdf"


def test_missing_model_lists_the_search_path(tmp_path):
    with pytest.raises(FileNotFoundError, match=str(tmp_path)):
        urdf_path("no_such_rover", search=[tmp_path])


@pytest.mark.integration
def test_non_editable_install_finds_the_models(tmp_path):
    """pip install . (not -e) into a fresh venv, then resolve the URDF from outside the repo."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    # the dependencies come from this interpreter's site-packages (a plain path entry, so an
    # editable install of smac_gym there stays inactive); smac_gym itself is installed as a copy
    purelib = "import sysconfig; print(sysconfig.get_path('purelib'))"
    site_dir = subprocess.run([str(python), "-c", purelib], check=True, capture_output=True,
                              text=True).stdout.strip()
    Path(site_dir, "deps.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", str(REPO)], check=True)
    script = textwrap.dedent("""
        import smac_gym.rover.assets as a
        path = a.urdf_path("rocker_bogie")
        assert "site-packages" in a.__file__, a.__file__
        assert "share" in str(path), path
        print(path)
    """)
    env = {k: v for k, v in os.environ.items() if k not in (ENV_VAR, "PYTHONPATH")}
    out = subprocess.run([str(python), "-c", script], cwd=tmp_path, env=env, check=True,
                         capture_output=True, text=True)
    assert out.stdout.strip() == str(venv / "share" / "smac_gym" / "urdf" / "rocker_bogie.urdf")
