"""Where the project's data lives (``sdf/``, ``scenarios/`` beside the
package, as an editable install or a source checkout lays them out)."""

from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent
SDF_DIR = PROJECT_ROOT / "sdf"
SCENARIO_DIR = PROJECT_ROOT / "scenarios"

LIFT_SDF = SDF_DIR / "scissor_lift.sdf"
"""The SDF of the paper's lift (``lift_sdf_text(LiftParameters())``)."""
PAPER_LIFT_YAML = SCENARIO_DIR / "lift_paper.yaml"
"""The paper's parameters, Tables 1-3, as YAML."""
MECHANISM_DIR = PROJECT_ROOT / "mechanisms"
PAPER_MECHANISM_YAML = MECHANISM_DIR / "paper_lift.yaml"
"""The paper's lift as Mechanism data (Tables 4-6) for the redundant model."""
