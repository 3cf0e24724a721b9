"""The committed results tables are their run folders' summary.md, and can go stale only loudly."""

import json
import re

import pytest

from smac_gym.evaluation import docs
from smac_gym.evaluation.summary import table_from_episodes
from tests.helpers import ROOT, load_script

#: A results table's header, as `smac_gym.evaluation.format_table` writes it.
RESULTS_HEADER = re.compile(r"^\|( rover \|)? policy \| terrain \| friction \| success \|", re.M)


def test_every_committed_table_is_its_summary_md():
    assert docs.stale() == [], "run: python -m smac_gym.evaluation.docs"


def test_every_results_table_is_embedded_from_a_run_folder():
    for path in docs.documents():
        outside = docs.BLOCK.sub("", path.read_text())
        assert not RESULTS_HEADER.search(outside), f"{path.name}: a results table typed in by hand"
        for match in docs.BLOCK.finditer(path.read_text()):
            summary = ROOT / match["source"]
            assert summary.name == "summary.md" and (summary.parent / "run.json").is_file()


def test_a_changed_table_is_found_and_rewritten(tmp_path):
    (tmp_path / "docs" / "run").mkdir(parents=True)
    (tmp_path / "docs" / "run" / "summary.md").write_text("| policy |\n|---|\n| smac |\n")
    page = tmp_path / "docs" / "results.md"
    page.write_text("Intro.\n<!-- table: docs/run/summary.md -->\n| policy |\n|---|\n| old |\n"
                    "<!-- end table -->\nAfter.\n")
    (tmp_path / "README.md").write_text("No tables.\n")
    assert docs.stale(tmp_path) == ["docs/results.md"]
    page.write_text(docs.embed(page.read_text(), tmp_path))
    assert "| smac |" in page.read_text() and "| old |" not in page.read_text()
    assert page.read_text().endswith("<!-- end table -->\nAfter.\n")
    assert docs.stale(tmp_path) == []


def _rebuilt(folder):
    """The table a run folder's episodes.csv gives, by the script that wrote it."""
    script = json.loads((folder / "run.json").read_text())["command"][1]
    if script.endswith("convergence.py"):
        module = load_script(ROOT / "baselines" / "convergence.py", "convergence")
        return module.table_from_episodes(folder)
    assert script.endswith("evaluate.py"), f"{folder}: no rebuild for {script}"
    return table_from_episodes(folder / "episodes.csv")


FOLDERS = sorted(path.parent for path in (ROOT / "docs").rglob("episodes.csv"))


@pytest.mark.parametrize("folder", FOLDERS, ids=[str(f.relative_to(ROOT)) for f in FOLDERS])
def test_every_committed_summary_follows_from_its_episodes(folder):
    assert (folder / "summary.md").read_text().rstrip("\n") == _rebuilt(folder), \
        f"{folder.relative_to(ROOT)}/summary.md is not what its episodes.csv gives"


def test_a_hand_edited_summary_is_caught(tmp_path):
    folder = ROOT / "docs" / "evaluation"
    rows = (folder / "episodes.csv").read_text().splitlines()
    edited = rows[:1] + [rows[1].replace(",1.0,0.", ",1.0,9.", 1)] + rows[2:]
    (tmp_path / "episodes.csv").write_text("\n".join(edited) + "\n")
    assert table_from_episodes(tmp_path / "episodes.csv") != \
        (folder / "summary.md").read_text().rstrip("\n")


#: A run's duration quoted beside its run folder: "514 s, `docs/evaluation/run.json`".
QUOTED_TIME = re.compile(r"(\d+) s[^`(]{0,40}`(docs/[\w/]+/run\.json)`")


def test_run_times_are_quoted_from_their_run_folders():
    quotes = [(path, match) for path in docs.documents()
              for match in QUOTED_TIME.finditer(path.read_text())]
    assert any(path.name == "README.md" for path, _ in quotes), "the README quotes no run time"
    for path, match in quotes:
        recorded = json.loads((ROOT / match[2]).read_text())["wall_time_s"]
        assert int(match[1]) == round(recorded), (
            f"{path.name} says {match[1]} s, {match[2]} records {recorded} s")
