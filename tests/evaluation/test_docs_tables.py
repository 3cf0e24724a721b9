"""The committed results tables are their run folders' summary.md, and can go stale only loudly."""

import re

from smac_gym.evaluation import docs
from tests.helpers import ROOT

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
