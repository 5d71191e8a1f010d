"""The design report renders with nothing or almost nothing, and says what is missing."""

from __future__ import annotations

import json

from gripcad.report.design_report import collect, write_report


def test_empty_report_lists_every_missing_section(tmp_path):
    html_path, json_path = write_report(collect(None), tmp_path)
    doc = json.loads(json_path.read_text())
    text = " ".join(doc["missing"])
    for what in ("params", "constraint table", "jaw-gap", "Table I", "best-grasp", "DE convergence", "BOM",
                 "reproducibility"):
        assert what in text
    assert doc["figures"] == []
    assert set(doc["tables"]) == {"table1", "reproducibility"}  # paper values and the empty repro table
    assert "Not available in this report" in html_path.read_text()


def test_corrupt_run_files_become_notes_not_crashes(tmp_path):
    rd = tmp_path / "run"
    rd.mkdir()
    (rd / "run.json").write_text("{not json")
    (rd / "history.jsonl").write_text('{"generation": 0, "index": 0, "objective": 1.0, "feasible": true, '
                                      '"reason": "none"}\n{"torn')
    (rd / "params.toml").write_text("x = [unclosed")
    _, json_path = write_report(collect(rd), tmp_path / "out")
    doc = json.loads(json_path.read_text())
    assert any("run.json could not be read" in m for m in doc["missing"])
    assert any("params.toml could not be read" in m for m in doc["missing"])
    assert doc["tables"]["failures"]["rows"] == [["none", 1]]
    assert len(doc["figures"]) == 2
