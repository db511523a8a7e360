"""Where `reproduce` writes a table and what a notebook shows (`committed_path`, `shown_result`)."""
from __future__ import annotations

import json

import vgpl_edu.experiments as experiments
from vgpl_edu.experiments import committed_path, reproduce, shown_result


def test_committed_path_keeps_paper_at_the_top_and_other_budgets_apart():
    assert committed_path("table2.1", "paper") == experiments.RESULTS_DIR / "table2.1.json"
    assert committed_path("table2.1", "lesson") == experiments.RESULTS_DIR / "lesson" / "table2.1.json"


def test_reproduce_at_lesson_leaves_the_paper_result_alone(tmp_path, monkeypatch):
    monkeypatch.setattr(experiments, "RESULTS_DIR", tmp_path)  # where the committed results are read
    monkeypatch.setattr(experiments.paths, "RESULTS_DIR", tmp_path)  # and where reproduce writes
    (tmp_path / "table3.1-baselines.json").write_text("{}")  # the committed paper table
    result = reproduce("table3.1-baselines", "smoke")
    assert result["path"] == str(tmp_path / "smoke" / "table3.1-baselines.json")
    assert (tmp_path / "table3.1-baselines.json").read_text() == "{}"


def test_shown_result_is_the_committed_one_unless_asked_to_retest(tmp_path, monkeypatch):
    monkeypatch.setattr(experiments, "RESULTS_DIR", tmp_path)
    result, said = shown_result("table3.1-baselines", "smoke")
    assert result is None and "no committed result" in said
    paper = reproduce("table3.1-baselines", "smoke", out_dir=tmp_path)  # stands in for the committed paper JSON
    result, said = shown_result("table3.1-baselines", "smoke")
    assert result["rows"] == paper["rows"] and said.startswith("budget 'smoke': NOTHING WAS RUN NOW")
    (tmp_path / "lesson").mkdir()
    (tmp_path / "lesson" / "table3.1-baselines.json").write_text(json.dumps(paper | {"rows": []}))
    result, said = shown_result("table3.1-baselines", "lesson")
    assert result["rows"] == [] and "retest=True runs it now" in said  # the committed lesson result, not run
    result, said = shown_result("table3.1-baselines", "lesson", retest=True)
    assert result["rows"] and said.startswith("run now at budget 'lesson'")
    assert json.loads((tmp_path / "lesson" / "table3.1-baselines.json").read_text())["rows"] == []  # left alone
