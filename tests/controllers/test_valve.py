"""The valve controller's law (``lift_drake.controllers.valve``): one law
for every scalar type, its float path written out."""

import random

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression

from lift_drake.controllers.valve import (INPUT_NAMES, PARAMETERS, ValveLaw,
                                          _written_law, parameter_values,
                                          valve_command, valve_law)
from lift_drake.scenario import load_scenario


def cases(n=200):
    """B1_hydraulic's parameters; random inputs around its motion, both
    directions of flow and either acting."""
    scenario = load_scenario("B1_hydraulic")
    values = parameter_values(scenario).tolist()
    rng = random.Random(5)
    for k in range(n):
        inputs = [rng.uniform(-0.3, 0.3), rng.uniform(-0.05, 0.05),
                  rng.uniform(-3e5, 3e5), rng.uniform(-0.3, 0.3),
                  rng.uniform(-0.05, 0.05), rng.uniform(0, 2e7),
                  rng.uniform(0, 2e7), rng.uniform(0, 2e7)]
        p = list(values)
        p[PARAMETERS.index("single")] = float(k % 2)
        yield inputs, p


def test_the_law_written_out_equals_the_law_to_the_bit():
    written = _written_law()
    for inputs, p in cases():
        assert written(inputs, p) == valve_command(
            inputs, dict(zip(PARAMETERS, p)))


def test_the_symbolic_law_is_the_same_law():
    # Drake evaluates the Expressions in its own order: equal to rounding
    # (1e-12 relative of the command, the flow and the rod's reference,
    # each a few dozen operations on doubles).
    inputs_v, params_v, outputs = valve_law()
    for inputs, p in cases(40):
        env = dict(zip(inputs_v + params_v, inputs + p))
        expected = valve_command(inputs, dict(zip(PARAMETERS, p)))
        got = [e.Evaluate(env) for e in outputs]
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-18)


def test_the_system_converts_to_every_scalar_type():
    """Float, AutoDiffXd and Expression systems give the law's values (and
    under AutoDiffXd its derivative by the chamber pressure, against a
    central difference: step 1 Pa of ~1e7, error ~1e-6 relative)."""
    law = ValveLaw()
    inputs, p = next(iter(cases(1)))
    outputs = {}
    for system in (law, law.ToAutoDiffXd(), law.ToSymbolic()):
        context = system.CreateDefaultContext()
        context.get_mutable_numeric_parameter(0).SetFromVector(p)
        system.get_input_port().FixValue(context, inputs)
        outputs[type(system).__name__] = system.get_output_port().Eval(
            context)
    for value in outputs.values():
        got = [v.value() if isinstance(v, AutoDiffXd) else
               v.Evaluate() if isinstance(v, Expression) else v
               for v in value]
        np.testing.assert_allclose(got, valve_command(
            inputs, dict(zip(PARAMETERS, p))), rtol=1e-12)

    ad = law.ToAutoDiffXd()
    context = ad.CreateDefaultContext()
    context.get_mutable_numeric_parameter(0).SetFromVector(p)
    i = INPUT_NAMES.index("p_a")
    seeded = [AutoDiffXd(v, [1.0 if k == i else 0.0]) for k, v in
              enumerate(inputs)]
    ad.get_input_port().FixValue(context, seeded)
    flow = ad.get_output_port().Eval(context)[1]

    def flow_at(p_a):
        shifted = list(inputs)
        shifted[i] = p_a
        return valve_command(shifted, dict(zip(PARAMETERS, p)))[1]

    central = (flow_at(inputs[i] + 1.0) - flow_at(inputs[i] - 1.0)) / 2.0
    assert flow.derivatives()[0] == pytest.approx(central, rel=1e-6)
