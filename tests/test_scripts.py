"""Every example script runs through the public API (short horizons)."""

import subprocess
import sys

import pytest

from conftest import PROJECT_ROOT

SCRIPTS = {
    "design_gains.py": ["--f-n", "3", "--xi", "0.9"],
    "simulate_minimal.py": ["--duration", "1"],
    "simulate_plant.py": ["--duration", "0.3", "--out", "{tmp}/b1.png"],
    "gain_sweep.py": ["--duration", "0.3", "--scales", "1", "2"],
    "controller_comparison.py": ["--duration", "0.3", "--out", "{tmp}"],
    "sizing_chart.py": ["--out", "{tmp}/sizing_chart.png"],
}


def test_every_script_is_tested():
    shipped = {p.name for p in (PROJECT_ROOT / "scripts").glob("*.py")}
    assert shipped == set(SCRIPTS)


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_script_runs(script, tmp_path):
    args = [a.replace("{tmp}", str(tmp_path)) for a in SCRIPTS[script]]
    done = subprocess.run(
        [sys.executable, str(PROJECT_ROOT / "scripts" / script), *args],
        capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip()
