"""lift_drake.scalars: the template systems' definition without pydrake's
stack walk gives the modules pydrake's own would."""

import inspect
import sys

from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression

from lift_drake.scalars import _module_from_stack


def _both(frame):
    # Called from the test: frame 2 of _module_from_stack (itself, this
    # function, the caller) is frame 1 of inspect.stack() here.
    return _module_from_stack(frame + 1), inspect.getmodule(
        inspect.stack()[frame][0])


def test_the_module_is_the_one_pydrake_finds():
    ours, pydrakes = _both(1)
    assert ours is pydrakes is sys.modules[__name__]


def test_a_frame_outside_any_module_is_looked_up_as_pydrake_does():
    namespace = {"__name__": "lift_drake_not_a_module", "_both": _both}
    exec("result = _both(1)", namespace)
    ours, pydrakes = namespace["result"]
    assert ours is pydrakes


def test_every_scalar_type_of_a_lift_system_is_defined_in_its_module():
    from lift_drake.controllers import anti_windup
    from lift_drake.drives import hydraulic

    for template, module in ((anti_windup.AntiWindupIntegrator_, anti_windup),
                             (hydraulic.HydraulicDrive_, hydraulic)):
        for T in (float, AutoDiffXd, Expression):
            cls = template[T]
            assert cls.__module__ == module.__name__
            assert getattr(module, cls.__name__) is cls   # for pickling
            assert cls.ToScalarType[AutoDiffXd] is not None
