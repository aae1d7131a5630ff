"""The lift's models behind one contract, and their registry.

A model is a Drake System (a Diagram or a LeafSystem) that also derives from
``LiftModel`` and has these named ports::

    input  ``control_force``   (1)  the actuator's force F_c (N);
    output ``lift_state``      (6)  [theta, theta', h, h', s, s']
                                    (``LIFT_STATE_NAMES``);
    output ``actuator_state``  (2)  position and speed of the actuated
                                    coordinate (today the roller's s, s');

and any further outputs it lists in ``extra_outputs`` (recorded with every
run, e.g. the plant's ``constraint_violation`` and ``platform_tilt``). Its
default context is a valid rest state at the lift's initial height, and
``SetRestState`` puts a context at rest at any height, all loops closed.
The physical parameters a sweep varies (the load mass) live in the model's
context and are set by ``SetLiftParameters``.

``MODELS`` maps a model's name to its class, built from a scenario by the
class method ``from_scenario(scenario, meshcat=None)``. Adding a model is one module here and one
entry below; ``diagram.build_diagram``, ``simulation.simulate``, the
figures and the contract test (``tests/models/test_contract.py``) then
use it with no other edit.
"""

import numpy as np

from lift_drake.errors import UserError
from lift_drake.registry import Entry, Registry

LIFT_STATE_NAMES = ("theta", "theta_dot", "h", "h_dot", "s", "s_dot")
"""Order of the entries of every model's ``lift_state`` output."""
ACTUATOR_STATE_NAMES = ("actuator_position", "actuator_speed")
"""Order of the entries of every model's ``actuator_state`` output."""


class LiftModel:
    """What every model offers besides its ports (a mixin of the model's
    Drake System class)."""

    label = "model"
    """How tables and figures name the model."""
    marker = "x"
    """Figure 13's marker of the model."""
    extra_outputs: dict = {}
    load_outputs: dict = {}
    """Output port name -> column names of the joints' forces
    (``lift_drake.loads``), recorded when the scenario asks
    (``record_loads``); empty: the model gives none."""
    gives_loads = False
    """True: the model's instances have ``load_outputs``."""
    load_signals: tuple = ()
    """The names of those outputs (the keys of ``load_outputs``)."""
    """Output port name -> column names of further recorded outputs."""
    on_wheels = False
    """True: the model stands the lift on its chassis's wheels when the
    scenario asks (``stability.on_wheels``, ``lift_drake.chassis``)."""
    is_discrete = False
    """True: the model steps itself (a discrete plant) and is recorded by
    loggers; False: it is integrated with error control and recorded from
    the integrator's dense output."""
    expected_cost = 0.01
    """Rough wall seconds per simulated second, for scheduling only."""
    max_stages = 1
    """The most scissor stages the model builds (None: any)."""
    actuator_types = ("roller",)
    """The actuators (``lift.actuator.type``) the model builds."""
    tilting_load = False
    """True: the model builds the compliant load mount
    (``lift.load.tilt_stiffness`` finite); False: its load is welded."""
    linearization_note = "it does not support AutoDiffXd"
    """Why ``lift_drake.analysis`` cannot linearize the model with Drake's
    Linearize; empty for a model it can."""
    draws_itself = False
    """True: the model has geometry and draws itself in meshcat while it
    runs; False: a run is replayed on the plant's geometry afterwards
    (``lift_drake.visualization.animate``)."""

    @classmethod
    def from_scenario(cls, scenario, meshcat=None) -> "LiftModel":
        """The model for ``scenario`` (its lift, its model settings);
        ``meshcat``: draw the model there if it has geometry."""
        raise NotImplementedError

    reads_mechanism_files = False
    """True: the model can take its mechanism from ``scenario.mechanism``."""

    @classmethod
    def check_scenario(cls, scenario) -> None:
        """Raises a one-line UserError for a setting of ``scenario`` this
        model cannot run (called by ``Scenario.validate``)."""

    def SetRestState(self, context, height: float) -> None:
        """Puts ``context`` (this model's own context) at rest at platform
        ``height``, every loop closed."""
        raise NotImplementedError

    def timed_events(self, scenario) -> list:
        """(time, what, action(root context)) the run applies at those
        times of simulated time (the ground giving way under a wheel); a
        discrete model's only."""
        return []

    def SetLiftParameters(self, context, lift) -> None:
        """Writes the context-settable parameters of ``lift``
        (``LiftParameters``; the load mass) into this model's context."""
        raise NotImplementedError

    batched_outputs: tuple = ()
    """The outputs that ``batch_outputs`` computes."""

    def batch_outputs(self, states: np.ndarray) -> dict:
        """The ``batched_outputs``, functions of this model's ``state``
        output alone, for many states at once (rows), as name -> (N, size)
        array: the same code as the ports, without a Python call per
        sample. A discrete model's recording uses it."""
        return {}

    def state_of_continuous(self, x: np.ndarray) -> np.ndarray | None:
        """The ``state`` output for rows x of this model's continuous state
        (all samples at once), if the model can say; None: it cannot. With
        it and a controller that batches its laws, a continuous model's
        run is recorded without one diagram evaluation per sample."""
        return None

    agreement_tolerance = 0.0
    """How far (m) this model's platform height may lie from the minimal
    model's over case B1 (10 s, output every 1 ms) with its default
    settings, and why: a property of the model's numerics, checked by the
    contract test."""
    rest_tolerance = 1e-12
    """How far from closing its loops (``residual_at_rest``) the model is
    allowed to be when posed at rest (round-off of its kinematics)."""

    def RestAccelerations(self, context) -> np.ndarray:
        """The accelerations of the model's coordinates at the state in
        ``context`` with every velocity zero and the input as given, the
        loops held closed: zero at a static equilibrium (eq. 39)."""
        raise NotImplementedError

    def run_statistics(self, context) -> dict:
        """Figures of a finished run that its recorded signals do not hold
        (e.g. the closure residual of the integrator's own states); put into
        ``RunResult.statistics``."""
        return {}

    def residual_at_rest(self, context) -> float:
        """How far ``context`` is from closing the loops (m, or the
        model's constraint units); 0 for a model without loops."""
        return 0.0


def check_mechanism_file(model: type, scenario) -> None:
    """Raises unless ``model`` reads mechanism files or none is named."""
    if scenario.mechanism is not None and not model.reads_mechanism_files:
        raise UserError(
            f"mechanism = {scenario.mechanism!r} cannot be used with model "
            f"{scenario.model!r}: it is built from the lift's parameters "
            "(mechanism files are read by: " + ", ".join(MODELS.names(
                where=lambda m: m.reads_mechanism_files)) + ")")


MODELS = Registry(
    "model",
    Entry("minimal", "lift_drake.models.minimal:MinimalLiftModel",
          "minimal-coordinate model of Section 4 (symbolic, one DOF)"),
    Entry("plant", "lift_drake.models.plant:PlantLiftModel",
          "3D MultibodyPlant from SDF, ball-constraint closures (SAP)"),
    Entry("redundant", "lift_drake.models.redundant:RedundantLiftModel",
          "redundant-coordinate model of Section 5 (Euler parameters, GCP)"),
    Entry("continuous_plant",
          "lift_drake.models.continuous_plant:ContinuousPlantLiftModel",
          "the same SDF in continuous time, closures exact (KKT + GCP)"),
)
"""The registered models (name -> a LiftModel class)."""


def model_class(name: str) -> type:
    """The registered class of model ``name`` (its label, marker, ...)."""
    return MODELS.get(name)


def make_model(scenario, meshcat=None) -> LiftModel:
    """The model that ``scenario.model`` names, built for ``scenario``."""
    return MODELS.get(scenario.model).from_scenario(scenario, meshcat)
