"""lift_drake.chain: any linkage's closed chain from its SDF, and
``lift-drake chain``."""

import csv
import json

import numpy as np
import pytest

from lift_drake.chain import ChainConfig, initial_state, simulate_chain
from lift_drake.cli import main
from lift_drake.errors import UserError
from lift_drake.linkages import n_four_bar_sdf
from lift_drake.models.continuous_plant import ClosedChain


def test_initial_state_solves_the_joints_not_given():
    chain = ClosedChain(n_four_bar_sdf(3), gravity=9.81)
    x = initial_state(chain, {"pivot_0": 0.2}, {"pivot_0": 1.0})
    q, v = x[:chain.n_q], x[chain.n_q:]
    names = list(chain.plant.GetPositionNames(add_model_instance_prefix=False))
    # The parallelogram: every crank turned as the first, the couplers
    # translating (their joints turned back by as much).
    for k in range(4):
        assert q[names.index(f"pivot_{k}_q")] == pytest.approx(0.2, abs=1e-12)
        assert v[names.index(f"pivot_{k}_q")] == pytest.approx(1.0, abs=1e-9)
    assert chain.closure_distances(q).max() <= 1e-12
    assert np.abs(chain.jacobian(q) @ v).max() <= 1e-12


@pytest.mark.parametrize("positions, velocities, message", [
    ({"crank": 0.1}, {}, r"position of joint 'crank': the SDF has no such "
     r"one-coordinate joint \(its joints: pivot_0, pivot_1, top_0\)"),
    ({}, {"pivot_0": float("nan")}, r"velocity of joint 'pivot_0' = nan is "
     "invalid"),
    ({}, {"pivot_0": 1.0, "pivot_1": -1.0}, r"the initial speeds of pivot_0,"
     r" pivot_1 are not compatible with the closures"),
])
def test_bad_initial_states_are_one_line_errors(positions, velocities,
                                                message):
    with pytest.raises(UserError, match=message):
        simulate_chain(n_four_bar_sdf(1), ChainConfig(
            duration=0.01, positions=positions, velocities=velocities))


def test_bad_sdf_and_settings_are_one_line_errors():
    with pytest.raises(UserError, match="the SDF does not parse"):
        simulate_chain("<sdf version='1.9'><model name='m'>", ChainConfig())
    with pytest.raises(UserError, match="duration = -1.0 is invalid"):
        simulate_chain(n_four_bar_sdf(1), ChainConfig(duration=-1.0))
    with pytest.raises(UserError, match="point 'P': the SDF has no body "
                       "'rotor'"):
        simulate_chain(n_four_bar_sdf(1), ChainConfig(
            duration=0.01, points={"P": ("rotor", (0, 0, 0))}))


def test_chain_command_writes_the_histories(tmp_path, capsys):
    sdf = tmp_path / "four_bar.sdf"
    sdf.write_text(n_four_bar_sdf(1))
    out = tmp_path / "out"
    assert main(["chain", str(sdf), "--duration", "0.2", "--velocity",
                 "pivot_0=1", "--point", "B0=crank_0:0.5,0,0", "--out",
                 str(out)]) == 0
    assert "four_bar: 21 samples over 0.2 s" in capsys.readouterr().out
    with open(out / "four_bar.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 21
    # B0 starts at the top of the vertical crank, moving at 1 m/s toward +x.
    assert float(rows[0]["B0.z"]) == pytest.approx(1.0, abs=1e-12)
    assert float(rows[0]["B0.vx"]) == pytest.approx(1.0, abs=1e-12)
    summary = json.loads((out / "four_bar_summary.json").read_text())
    assert summary["max_closure_residual"] <= 1e-9
    assert main(["chain", "A02", "--windows", "1", "--velocity", "pivot_0",
                 "--out", str(out)]) == 2
    assert "--velocity 'pivot_0' is invalid" in capsys.readouterr().err
