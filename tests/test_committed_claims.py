"""Every committed result (paper and lesson) keeps its word (issue 30): a claim judged against a learned
baseline whose test score was not above Random's (its `baseline_vs_random`) says "baseline did not learn",
never "holds"; and every learned row records whether its training improved (`utils.training`)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from vgpl_edu.utils.stats import BASELINE_DID_NOT_LEARN, HOLDS, VERDICTS

RESULTS = Path(__file__).resolve().parents[1] / "data" / "results"
PATHS = sorted(RESULTS.glob("*.json")) + sorted(RESULTS.glob("lesson/*.json"))
IDS = [str(p.relative_to(RESULTS)) for p in PATHS]


def claims_of(result: dict) -> list[dict]:
    """The claims a result stores, wherever its table keeps them (top level or beside its extra rows)."""
    found = []

    def walk(x):
        if isinstance(x, dict):
            if "verdict" in x and "claim" in x:
                found.append(x)
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)

    walk({k: v for k, v in result.items() if k != "dissertation"})
    return found


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_no_claim_holds_against_a_baseline_that_did_not_learn(path):
    for c in claims_of(json.loads(path.read_text())):
        assert c["verdict"] in VERDICTS, (c["claim"], c["verdict"])
        gate = c.get("baseline_vs_random")
        if gate is not None and gate != HOLDS:
            assert c["verdict"] == BASELINE_DID_NOT_LEARN, (path.name, c["claim"], c["verdict"], gate)


TRAINED_TABLES = ["table2.1", "table3.1", "table3.2", "table4.1", "table4.3", "table4.4", "table5.1", "table5.3",
                  "table5.4", "table5.5", "table5.6", "table6.1"]


@pytest.mark.parametrize("name", TRAINED_TABLES)
def test_learned_rows_record_their_training(name):
    rows = json.loads((RESULTS / f"{name}.json").read_text())["rows"]
    learned = [r for r in rows if r.get("n_seeds")]
    assert learned, name
    fields = [r for r in learned if "train_SR_last" in r or "train_loss_last" in r]
    assert fields, f"{name}: no learned row records its training (train_SR_last / train_loss_last)"
