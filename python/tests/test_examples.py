"""The worked example of docs/agents.md runs on a small budget: an agent of one's own, recorded, replayed, beside C-GRAIL."""

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "examples"))

import compare_baseline  # noqa: E402

import cgrail  # noqa: E402


def test_the_baseline_beside_c_grail_in_one_table_and_one_figure(tmp_path, capsys):
    assert compare_baseline.main(["--trials", "2000", "--dir", str(tmp_path), "--episodes", "1"]) == 0
    out = capsys.readouterr().out
    assert "replay verified (2000 trials re-simulated)" in out
    table = (tmp_path / "table.md").read_text().splitlines()
    assert len(table) == 2 + 6, table
    assert {r.split("|")[1].strip() for r in table[2:]} == {"competence-baseline", "c-grail"}
    svg = (tmp_path / "curves.svg").read_text()
    assert "competence-baseline" in svg and "c-grail" in svg
    # Both eval documents are cgrail eval's format, one table's worth.
    for name in ("competence-baseline", "c-grail"):
        doc = (tmp_path / f"{name}-eval.json").read_text()
        assert '"format": "cgrail-eval/1"' in doc
    # The recording is an outside agent's, with the agent's own fields.
    t = cgrail.read(tmp_path / "competence-baseline.mcap")
    assert t.num_rows == 2000
    assert t.schema.metadata[b"cgrail.system"] == b"competence-baseline"
