import json
import shutil

import numpy as np
import pytest

from lift_drake.campaign import DRIVE_CASES, run_campaign
from lift_drake.models import MODELS
from lift_drake.scenario import AGREEMENT_TESTS, PAPER_CASES

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_every_output_is_written_and_parses(campaign):
    out, results, messages = campaign
    labels = list(PAPER_CASES) + [f"{t}_{m}" for t in (*AGREEMENT_TESTS,
                                                       *DRIVE_CASES)
                                  for m in MODELS.names()]
    for label in labels:
        path = out / "timeseries" / f"{label}.csv"
        header = path.read_text().splitlines()[0].split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1)
        assert header[:4] == ["t", "theta", "theta_dot", "h"]
        assert data.shape == (401, len(header))        # 0.4 s every 1 ms
        assert np.all(np.isfinite(data))
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["runs"]) == set(labels)
    assert metrics["runs"]["B1"]["max_constraint_violation"] > 0
    assert set(metrics["table10"]) == set(PAPER_CASES)
    tables = (out / "tables.md").read_text()
    for title in ("Table 8", "Table 9", "Table 10", "agreement"):
        assert title in tables
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert figures == ["fig04_bar.png", "fig05_platform.png",
                       "fig06_roller.png", "fig07_forces.png",
                       "fig08_bar.png", "fig09_platform.png",
                       "fig10_roller.png", "fig11_forces.png",
                       "fig13_agreement.png"]
    assert sorted(p.name for p in (out / "drives").iterdir()) == sorted(
        f"{case}.png" for case in DRIVE_CASES)
    for png in [*(out / "figures").glob("*.png"),
                *(out / "drives").glob("*.png")]:
        assert png.read_bytes()[:8] == PNG_MAGIC
    for case in DRIVE_CASES:       # a table per drive scenario, every model
        section = tables.split(f"**Drive scenario {case}:")[1].split(
            "\n\n")[1]
        assert [row.split("|")[1].strip() for row in
                section.splitlines()[2:]] == list(MODELS.names())
    for model in MODELS.names():
        assert "digraph" in (out / f"diagram_{model}.dot").read_text()
        if shutil.which("dot"):
            assert (out / f"diagram_{model}.png").read_bytes()[:8] == \
                PNG_MAGIC
    assert not list(out.rglob("*.tmp"))     # nothing half-written
    assert not list((out / ".lift_drake").glob("staging-*"))   # staging gone
    assert sorted(p.name for p in out.parent.iterdir()) == ["out"]
    assert any("[1/" in m for m in messages)
    # The closing summary lists exactly the files written (the marker
    # folder aside).
    on_disk = sorted(str(p.relative_to(out)) for p in out.rglob("*")
                     if p.is_file() and ".lift_drake" not in p.parts)
    assert results.files == on_disk
    assert "report.html" in results.files_summary()


def test_a_failed_campaign_leaves_the_previous_result(tmp_path,
                                                      monkeypatch):
    """The outputs are staged and replace the earlier ones only when
    complete: a campaign that fails midway leaves the older one whole."""
    import lift_drake.campaign as campaign_module
    from lift_drake.outputs import open_output

    out = tmp_path / "result"
    with open_output(out, "campaign") as earlier:
        earlier.write_text("tables.md", "the previous campaign")

    def broken_figure(*args, **kwargs):
        raise RuntimeError("disk full (simulated)")

    monkeypatch.setattr(campaign_module.figures, "case_figure",
                        broken_figure)
    with pytest.raises(RuntimeError, match="simulated"):
        run_campaign(out, duration=0.05, jobs=1, progress=lambda m: None)
    assert sorted(p.name for p in out.iterdir()) == [".lift_drake",
                                                     "tables.md"]
    assert not list((out / ".lift_drake").glob("staging-*"))
    assert (out / "tables.md").read_text() == "the previous campaign"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result"]


def test_campaign_results_are_consistent(campaign):
    _, results, _ = campaign
    # A1 (minimal) and B1 (plant) share parameters: same motion to the
    # plant's first-order time-stepping error over 0.4 s (< 5e-3 m, see
    # test_agreement.py).
    dh = np.abs(results.runs["A1"]["h"] - results.runs["B1"]["h"]).max()
    assert dh < 5e-3
    assert results.agreement["static_max_height_deviation"]["minimal"] < 1e-12


def test_b_cases_on_another_model():
    from lift_drake.campaign import campaign_scenarios

    jobs = dict(campaign_scenarios(b_model="redundant", duration=2.0))
    assert [jobs[c].model for c in PAPER_CASES] == ["minimal"] * 3 + \
        ["redundant"] * 3
    assert jobs["static_plant"].duration == 1.0     # its own, shorter
    assert jobs["B2"].duration == 2.0
    assert len(jobs) == len(PAPER_CASES) + (
        len(AGREEMENT_TESTS) + len(DRIVE_CASES)) * len(MODELS.names())
    assert jobs["N3_electric_redundant"].drive.type == "electric"
    without = campaign_scenarios(duration=2.0, drives=False)
    assert len(without) == len(PAPER_CASES) + len(AGREEMENT_TESTS) * len(
        MODELS.names())
