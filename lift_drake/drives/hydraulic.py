"""The hydraulic drive: pump, relief valve, proportional directional
valve, cylinder chambers, load-holding valve, in continuous time.

Lumped volumes and orifice flows, as the fluid-power literature models a
valve-controlled cylinder (H. E. Merritt, *Hydraulic Control Systems*,
Wiley 1967, ch. 2-5; N. D. Manring, *Hydraulic Control Systems*, Wiley
2005) and as Simscape Fluids' isothermal blocks and Project Chrono's
``ChHydraulicActuator`` (after Rahikainen et al., *Multibody System
Dynamics* 50, 2020) do. Every value is a numeric parameter of the context
and every law is written once for any scalar (``hydraulic_law``): the
drive is a LeafSystem that converts to AutoDiffXd and Expression, so
``Linearize`` and symbolic analysis run through it (its flows are
evaluated in Python: one evaluation costs about 0.2 ms).

The circuit (``HydraulicConfig``), gauge pressures, tank at p_T:

* **Supply** (node s): a fixed-displacement pump of flow Q_p into the
  supply volume V_s, a relief valve to the tank with the linear
  characteristic Q_r = Q_p max(0, (p_s - p_crack) / (p_full - p_crack))
  (cracking at p_crack, the pump's whole flow at p_full); or an ideal
  supply at a constant pressure.
* **Directional valve**: a spool of second-order dynamics (natural
  frequency ``bandwidth``, damping ratio), command u in [-1, 1], overlap
  o (no flow while |x_s| <= o), opening a = (|x_s| - o) / (1 - o); each
  metering edge an orifice rated by its nominal flow Q_n at the nominal
  pressure drop dp_n,

      Q = K_v a dp / (dp^2 + p_l^2)^(1/4),   K_v = Q_n / sqrt(dp_n),

  the turbulent orifice's K_v a sqrt(|dp|) sign(dp) far from dp = 0 and a
  laminar line of slope K_v a / sqrt(p_l) near it, so the derivative
  stays bounded (Chrono linearizes below 2 bar; Simscape's orifices have
  a laminar transition pressure the same way).
* **Single-acting cylinder** (raised by the pump, lowered by gravity):
  u > 0 meters the pump to the line L (P -> A), u < 0 lowers the line to
  the tank through a pressure-compensated flow control, Q = a Q_lower
  dp / (dp^4 + p_c^4)^(1/4): its set flow whatever the payload once dp is
  above the compensator's p_c (0.3 % short at 3 p_c), an orifice's below. **Double-acting**: a 4/3 valve, P -> A
  with B -> T for u > 0, P -> B with A -> T for u < 0.
* **Load holding** at the cylinder's port A, between the line L and the
  chamber: ``check`` (single-acting: a pilot-operated check valve, free
  flow L -> A above its cracking pressure, and open both ways only while
  lowering is commanded, the electrically piloted poppet of a scissor
  lift's lowering valve; seat leakage otherwise), ``counterbalance``
  (double-acting: free flow L -> A, and A -> L once p_A + r p_B exceeds
  its setting, r the pilot ratio, fully open ``range`` above it), or
  ``none`` (the line and the chamber are one volume). Either is one
  poppet of one flow area: into the chamber it passes the larger of its
  free flow (K_h at the drop less the cracking pressure) and its piloted
  opening's, out of the chamber the piloted opening's.
* **Chambers**: V_i p_i' = beta_e(p_i) (Q_i -+ A_i x' - leakage), with V_i
  the dead, hose and swept volumes; the effective bulk modulus combines
  the oil with its entrained air (Simscape's mixture: E = E_l (1 + alpha
  (p_a / p_abs)^(1/n)) / (1 + alpha p_a^(1/n) E_l / (n p_abs^((n+1)/n))),
  alpha the air volume fraction at atmospheric pressure p_a, n its
  polytropic index) in series with the hose's and the cylinder's walls,
  each over its share of the volume (Chrono's 150 MPa hose, 31.5 GPa
  cylinder): 1/beta_e = 1/E + (V_h/V)/beta_h + (1 - V_h/V)/beta_c; or a
  constant beta_e.
* **Rod**: its extension x = x_0 + sigma (q - q_0) of the actuated
  coordinate q (sigma = ``Actuation.extension_sign``: the cylinder's
  length grows with x; the paper's roller moves toward O as x grows), its
  force F = p_A A_A - p_B A_B - F_C tanh(x'/eps) - c x' (seal friction,
  regularized as the guides'), and sigma F on the actuated coordinate.
* **Faults**: a hose burst at T opens the line L to the tank through an
  orifice of diameter d_b and discharge coefficient C_d, Q = C_d pi
  d_b^2 / 4 sqrt(2 dp / rho) (regularized as above).
* **Energy**: the pump's work (p_s - p_T) Q_p, the losses dp Q of the
  valve's edges, the relief, the load holding (and its leakage), the
  burst and the piston's leakage, the seal friction F_f x', the
  hydraulic work on the rod and the energy the oil stores, each
  integrated as a state: pump work = losses + stored + rod work holds by
  construction of the flows (``tests/drives/test_hydraulic.py`` checks it
  against the lift's own energy).

Default values: Chrono's circuit (80 mm bore, 35 mm rod, 24 L/min at
35 bar, a 35 Hz valve, oil 1.5 GPa, hoses 150 MPa), Simscape's fluid
(850 kg/m^3, air 0.5 %), a relief at 200-220 bar, and a lift's longer
hoses (0.3 L each); a lift's designer sets their own (``lift-drake
statics`` sizes the bore and the pump).
"""

import cmath
import functools
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector_, LeafSystem_, ValueProducer

from lift_drake import rkc
from lift_drake.drives import LiftDrive, fault_times
from lift_drake.errors import UserError, check_choice
from lift_drake.parameters import check_nonnegative, check_positive
from lift_drake.scalars import (SteppedOrContinuousState, clamp, select,
                                smax, smin, spow, tanh, template_system,
                                value_of)
from lift_drake.traced import call, write_out

P_REF = 1e7
"""Pa: the unit of the pressure states (the integrator's error control
expects states of order one; in pascals it forces tiny steps)."""
E_REF = 1e4
"""J: the unit of the energy states."""


@dataclass
class CylinderConfig:
    """The hydraulic cylinder."""

    acting: str = "single"
    """'single' (the common scissor lift: raised by the pump, lowered by
    gravity; the rod side vented) or 'double'."""
    bore: float = 0.08
    """m: the piston's diameter (Chrono's 80 mm)."""
    rod: float = 0.035
    """m: the rod's diameter (Chrono's 35 mm)."""
    stroke: float = 0.0
    """m: the rod's travel; 0: the lift's own (the cylinder actuator's
    open minus closed length, or the roller's travel from h_0 to h_e plus
    ``end_clearance`` at each end)."""
    end_clearance: float = 0.02
    """m: the rod's distance from its ends at the lowest and highest
    heights of the travel (``stroke`` 0)."""
    dead_volume_a: float = 2e-4
    """m^3: chamber A's volume at full retraction: the piston's clearance,
    the port and the load-holding valve's block screwed into it."""
    dead_volume_b: float = 5e-5
    """m^3: chamber B's volume at full extension."""
    hose_volume_a: float = 3e-4
    """m^3: the line from the valve to port A: 2.4 m of 1/2" hose from a
    power unit on the chassis to the cylinder (Chrono's arm has 3.1e-5
    m^3, a tenth)."""
    hose_volume_b: float = 3e-4
    """m^3: the line to port B."""
    coulomb_friction: float = 200.0
    """N: the seals' Coulomb friction."""
    viscous_friction: float = 2000.0
    """N s/m: the seals' viscous friction."""
    friction_regularization: float = 1e-3
    """m/s: the speed over which the Coulomb friction builds up."""
    leakage: float = 0.0
    """m^3/(s Pa): past the piston (to the vented side, or A to B)."""

    def validate(self, prefix: str) -> None:
        check_choice(f"{prefix}.acting", self.acting, ("single", "double"))
        for name in ("bore", "rod", "end_clearance", "dead_volume_a",
                     "dead_volume_b", "hose_volume_a", "hose_volume_b",
                     "friction_regularization"):
            check_positive(f"{prefix}.{name}", getattr(self, name))
        for name in ("stroke", "coulomb_friction", "viscous_friction",
                     "leakage"):
            check_nonnegative(f"{prefix}.{name}", getattr(self, name))
        if not self.rod < self.bore:
            raise UserError(f"{prefix}.rod = {self.rod!r} m is invalid: "
                            f"must be below bore = {self.bore!r} m")

    @property
    def area_a(self) -> float:
        return math.pi * self.bore**2 / 4

    @property
    def area_b(self) -> float:
        return math.pi * (self.bore**2 - self.rod**2) / 4


@dataclass
class OilConfig:
    """The oil and the compliance of what holds it."""

    density: float = 850.0
    """kg/m^3 (Simscape's default fluid)."""
    bulk_modulus: float = 1.5e9
    """Pa: the pure oil's (Chrono's mineral oil)."""
    air_fraction: float = 0.005
    """Entrained air's volume fraction at atmospheric pressure
    (Simscape's default)."""
    polytropic_index: float = 1.4
    """n of the air's compression."""
    atmospheric_pressure: float = 101325.0
    """Pa (absolute)."""
    hose_bulk_modulus: float = 1.5e8
    """Pa: the hoses' compliance as a bulk modulus (Chrono's)."""
    cylinder_bulk_modulus: float = 3.15e10
    """Pa: the cylinder's walls' (Chrono's)."""
    constant_bulk_modulus: float = 0.0
    """Pa: > 0 replaces the pressure-dependent effective bulk modulus by
    this constant."""

    def validate(self, prefix: str) -> None:
        for name in ("density", "bulk_modulus", "polytropic_index",
                     "atmospheric_pressure", "hose_bulk_modulus",
                     "cylinder_bulk_modulus"):
            check_positive(f"{prefix}.{name}", getattr(self, name))
        for name in ("air_fraction", "constant_bulk_modulus"):
            check_nonnegative(f"{prefix}.{name}", getattr(self, name))


@dataclass
class ValveConfig:
    """The proportional directional valve."""

    nominal_flow: float = 4e-4
    """m^3/s through one metering edge fully open at the nominal pressure
    drop (Chrono's 24 L/min)."""
    nominal_pressure_drop: float = 3.5e6
    """Pa (35 bar, the usual rating)."""
    laminar_pressure: float = 2e5
    """Pa: below this drop the orifice's flow is laminar (Chrono: 2 bar)."""
    bandwidth: float = 35.0
    """Hz: the spool's natural frequency (Chrono's valve: -45 deg at
    35 Hz)."""
    damping_ratio: float = 0.8
    """The spool's damping ratio."""
    overlap: float = 0.05
    """The dead band: the spool travel (of 1) before an edge opens."""

    def validate(self, prefix: str) -> None:
        for name in ("nominal_flow", "nominal_pressure_drop",
                     "laminar_pressure", "bandwidth", "damping_ratio"):
            check_positive(f"{prefix}.{name}", getattr(self, name))
        if not 0 <= self.overlap < 1:
            raise UserError(f"{prefix}.overlap = {self.overlap!r} is "
                            "invalid: must lie in [0, 1)")


@dataclass
class SupplyConfig:
    """What feeds the valve."""

    type: str = "pump"
    """'pump' (fixed displacement, relief valve) or 'pressure' (an ideal
    source at ``pressure``)."""
    pressure: float = 2e7
    """Pa: the ideal source's pressure (type 'pressure')."""
    pump_flow: float = 4e-4
    """m^3/s: displacement x speed (24 L/min)."""
    volume: float = 0.0
    """m^3: the pump's outlet line and the valve block up to the valve's
    metering edges; 0 (the default): quasi-static, a volume so small
    (0.5 L settles within a millisecond) that its pressure is the balance
    of the pump's, the relief's and the valve's flows at each instant,
    which spares the integrator a mode of 1,000 1/s."""
    relief_cracking: float = 2e7
    """Pa: the relief valve opens (200 bar)."""
    relief_full_flow: float = 2.2e7
    """Pa: the relief passes the pump's whole flow."""
    tank_pressure: float = 0.0
    """Pa (gauge): the return line's."""

    def validate(self, prefix: str) -> None:
        check_choice(f"{prefix}.type", self.type, ("pump", "pressure"))
        for name in ("pressure", "pump_flow", "relief_cracking"):
            check_positive(f"{prefix}.{name}", getattr(self, name))
        check_nonnegative(f"{prefix}.volume", self.volume)
        if not self.relief_full_flow > self.relief_cracking:
            raise UserError(
                f"{prefix}.relief_full_flow = {self.relief_full_flow!r} Pa "
                "is invalid: must exceed relief_cracking = "
                f"{self.relief_cracking!r} Pa")
        check_nonnegative(f"{prefix}.tank_pressure", self.tank_pressure)

    @property
    def highest_pressure(self) -> float:
        """Pa: the most the supply holds a load with: the relief's
        cracking pressure (a pump) or the source's (type 'pressure')."""
        return self.relief_cracking if self.type == "pump" else self.pressure


@dataclass
class LoadHoldingConfig:
    """The valve at the cylinder's port A that holds the load, and the
    single-acting lift's lowering."""

    type: str = "check"
    """'check' (single-acting: pilot-operated check), 'counterbalance'
    (double-acting) or 'none'."""
    cracking_pressure: float = 3e5
    """Pa: the check's (free flow into the chamber)."""
    nominal_flow: float = 8e-4
    """m^3/s through it fully open at the valve's nominal pressure drop."""
    seat_leakage: float = 1e-15
    """m^3/(s Pa): through it closed (a poppet seat: 1e-15 leaks 0.02
    cm^3/min at 200 bar)."""
    pilot_band: float = 0.1
    """The lowering command (of 1) at which the check's poppet is fully
    open."""
    setting: float = 2.6e7
    """Pa: the counterbalance valve's: above the largest load pressure."""
    pilot_ratio: float = 4.0
    """r of the counterbalance valve (3:1 or 4:1 are typical)."""
    range: float = 2e6
    """Pa: above its setting the counterbalance valve is fully open."""
    lowering_flow: float = 2e-4
    """m^3/s: the single-acting lift's pressure-compensated lowering flow
    at full command."""
    compensator_pressure: float = 5e5
    """Pa: the flow control's compensator holds its flow for drops above
    this (its spring, 5 bar)."""

    def validate(self, prefix: str) -> None:
        check_choice(f"{prefix}.type", self.type,
                     ("check", "counterbalance", "none"))
        for name in ("nominal_flow", "pilot_band", "setting", "pilot_ratio",
                     "range", "lowering_flow", "compensator_pressure"):
            check_positive(f"{prefix}.{name}", getattr(self, name))
        for name in ("cracking_pressure", "seat_leakage"):
            check_nonnegative(f"{prefix}.{name}", getattr(self, name))


@dataclass
class BurstConfig:
    """The opening a hose burst makes (``faults: [{type: hose_burst,
    time: T}]``)."""

    diameter: float = 0.004
    """m."""
    discharge_coefficient: float = 0.7

    def validate(self, prefix: str) -> None:
        check_positive(f"{prefix}.diameter", self.diameter)
        check_positive(f"{prefix}.discharge_coefficient",
                       self.discharge_coefficient)


@dataclass
class HydraulicConfig:
    """The hydraulic drive (``drive: {type: hydraulic, hydraulic: {...}}``;
    the module docstring gives the equations and where the defaults come
    from)."""

    cylinder: CylinderConfig = field(default_factory=CylinderConfig)
    oil: OilConfig = field(default_factory=OilConfig)
    valve: ValveConfig = field(default_factory=ValveConfig)
    supply: SupplyConfig = field(default_factory=SupplyConfig)
    load_holding: LoadHoldingConfig = field(
        default_factory=LoadHoldingConfig)
    burst: BurstConfig = field(default_factory=BurstConfig)

    def validate(self, prefix: str = "drive.hydraulic") -> "HydraulicConfig":
        for name in ("cylinder", "oil", "valve", "supply", "load_holding",
                     "burst"):
            getattr(self, name).validate(f"{prefix}.{name}")
        acting, holding = self.cylinder.acting, self.load_holding.type
        if (acting, holding) in (("single", "counterbalance"),
                                 ("double", "check")):
            raise UserError(
                f"{prefix}.load_holding.type = {holding!r} is invalid for a "
                f"{acting}-acting cylinder: use "
                + ("check or none" if acting == "single"
                   else "counterbalance or none"))
        return self


CONFIG = HydraulicConfig
"""The settings of the drive (``drives.DriveConfig``'s field
``hydraulic``)."""

STRUCTURE = ("cylinder.acting", "supply.type", "supply.volume",
             "load_holding.type")
"""The settings that shape the drive's equations (the others are numeric
parameters of the context; a supply's volume decides whether its pressure
is a state)."""

PARAMETERS = (
    "sigma", "x_0", "q_0", "stroke", "area_a", "area_b", "volume_a",
    "volume_b", "hose_a", "hose_b", "coulomb", "viscous", "friction_eps",
    "piston_leakage", "rho", "E_l", "alpha", "n_air", "p_atm", "beta_hose",
    "beta_cyl", "beta_const", "K_v", "p_lam", "omega_s", "zeta_s", "overlap",
    "p_supply", "pump_flow", "volume_s", "p_crack", "p_full", "p_tank",
    "cracking", "K_hold", "seat_leak", "pilot_band", "cb_setting",
    "cb_ratio", "cb_range", "lowering_flow", "p_comp", "burst_area",
    "burst_time")
"""The drive's numeric parameters, in the order of its parameter
vector (``parameter_values``)."""


def rod_geometry(config: HydraulicConfig, lift, start_height: float):
    """(sigma, x_0, q_0, stroke): the rod's extension x = x_0 + sigma (q -
    q_0) of the actuated coordinate q, at the start q_0 = q(h_0), and the
    stroke: the mechanism's cylinder's own (open minus closed length), or
    the travel from h_0 to h_e plus ``end_clearance`` at each end."""
    actuation = lift.actuator
    sigma = actuation.extension_sign
    q_0 = lift.actuator_position(lift.theta_of_height(start_height))
    heights = (start_height, lift.physical.final_height)
    qs = [lift.actuator_position(lift.theta_of_height(h)) for h in heights]
    if actuation.type == "cylinder":
        stroke = actuation.open_length - actuation.closed_length
        x_0 = q_0 - actuation.closed_length
    else:
        clearance = config.cylinder.end_clearance
        travel = abs(qs[1] - qs[0])
        stroke = config.cylinder.stroke or travel + 2 * clearance
        lowest = min(sigma * (q - q_0) for q in qs)
        x_0 = clearance - lowest
    return sigma, x_0, q_0, stroke


def parameter_values(config: HydraulicConfig, scenario) -> np.ndarray:
    """The parameter vector (``PARAMETERS``) of ``config`` for the lift of
    ``scenario``."""
    lift = scenario.lift
    c, o, v, s, h, b = (config.cylinder, config.oil, config.valve,
                        config.supply, config.load_holding, config.burst)
    sigma, x_0, q_0, stroke = rod_geometry(config, lift,
                                           scenario.start_height)
    bursts = fault_times(scenario, "hose_burst")
    values = dict(
        sigma=sigma, x_0=x_0, q_0=q_0, stroke=stroke, area_a=c.area_a,
        area_b=c.area_b, volume_a=c.dead_volume_a, volume_b=c.dead_volume_b,
        hose_a=c.hose_volume_a, hose_b=c.hose_volume_b,
        coulomb=c.coulomb_friction, viscous=c.viscous_friction,
        friction_eps=c.friction_regularization, piston_leakage=c.leakage,
        rho=o.density, E_l=o.bulk_modulus, alpha=o.air_fraction,
        n_air=o.polytropic_index, p_atm=o.atmospheric_pressure,
        beta_hose=o.hose_bulk_modulus, beta_cyl=o.cylinder_bulk_modulus,
        beta_const=o.constant_bulk_modulus,
        K_v=v.nominal_flow / math.sqrt(v.nominal_pressure_drop),
        p_lam=v.laminar_pressure, omega_s=2 * math.pi * v.bandwidth,
        zeta_s=v.damping_ratio, overlap=v.overlap, p_supply=s.pressure,
        pump_flow=s.pump_flow, volume_s=s.volume, p_crack=s.relief_cracking,
        p_full=s.relief_full_flow, p_tank=s.tank_pressure,
        cracking=h.cracking_pressure,
        K_hold=h.nominal_flow / math.sqrt(v.nominal_pressure_drop),
        seat_leak=h.seat_leakage, pilot_band=h.pilot_band,
        cb_setting=h.setting, cb_ratio=h.pilot_ratio, cb_range=h.range,
        lowering_flow=h.lowering_flow, p_comp=h.compensator_pressure,
        burst_area=(b.discharge_coefficient * math.pi * b.diameter**2 / 4
                    * math.sqrt(2 / o.density)),
        burst_time=bursts[0] if bursts else math.inf)
    return np.array([values[name] for name in PARAMETERS])


def orifice(conductance, dp, p_laminar):
    """K dp / (dp^2 + p_l^2)^(1/4): sqrt-law far from dp = 0, laminar near
    it (the module docstring)."""
    return conductance * dp / spow(dp * dp + p_laminar * p_laminar, 0.25)


def mixture_bulk_modulus(p, P):
    """The oil's with its entrained air at gauge pressure ``p``
    (Simscape's mixture formula; P: the parameters by name)."""
    p_atm = P["p_atm"]
    p_abs = smax(p + p_atm, 0.01 * p_atm)
    n, alpha, E_l = P["n_air"], P["alpha"], P["E_l"]
    return E_l * (1 + alpha * spow(p_atm / p_abs, 1 / n)) / (
        1 + alpha * spow(p_atm, 1 / n) * E_l
        / (n * spow(p_abs, (n + 1) / n)))


def effective_bulk_modulus(p, volume, hose, P):
    """beta_e of a chamber of ``volume`` of which ``hose`` is hose: the
    mixture's in series with the hose's and the cylinder's walls (or the
    constant)."""
    if value_of(P["beta_const"]) > 0:
        return P["beta_const"]
    return _with_walls(mixture_bulk_modulus(p, P), volume, hose, P)


def _with_walls(modulus, volume, hose, P):
    """``modulus`` in series with the hose's and the cylinder's walls,
    each over its share of ``volume`` (of which ``hose`` is hose)."""
    share = hose / volume
    return 1 / (1 / modulus + share / P["beta_hose"]
                + (1 - share) / P["beta_cyl"])


STATE_NAMES = ("spool", "spool_rate", "supply_pressure", "line_pressure",
               "chamber_a_pressure", "chamber_b_pressure", "pump_work",
               "valve_loss", "relief_loss", "holding_loss", "friction_loss",
               "rod_work", "oil_energy")
"""The drive's states (the pressures in units of P_REF, the energies of
E_REF, the spool's rate of its natural frequency); absent nodes (a vented
chamber B, an ideal supply, a line merged with its chamber) stay
constant."""
OUTPUT_NAMES = ("spool", "supply_pressure", "line_pressure",
                "chamber_a_pressure", "chamber_b_pressure", "pump_flow",
                "relief_flow", "valve_flow", "pump_work", "valve_loss",
                "relief_loss", "holding_loss", "friction_loss", "rod_work",
                "oil_energy")
"""The ``drive_state`` columns, functions of the drive's state alone (so a
controller may feed back on them): pressures in Pa, flows in m^3/s,
energies in J. The rod's extension and speed follow from the run's
actuator_state (``rod_geometry``)."""
VALVE_FLOWS = ("valve_PA", "valve_AT", "valve_PB", "valve_BT", "lowering")
HOLDING_FLOWS = ("holding", "seat", "burst", "piston_leak")


def pressures(structure: dict, state, P, supply=None) -> dict:
    """Node -> gauge pressure (Pa): the supply s, the line L (the chamber
    A's own when there is no load-holding valve), the chambers A and B (0:
    vented), the tank T. ``supply``: a quasi-static supply's pressure,
    when the caller has it."""
    single = structure["acting"] == "single"
    zero = 0.0 * state[0]
    p = {"T": P["p_tank"] + zero, "A": state[4] * P_REF,
         "B": zero if single else state[5] * P_REF}
    p["L"] = state[3] * P_REF if structure["holding"] != "none" else p["A"]
    if structure["supply"] == "pressure":
        p["s"] = P["p_supply"] + zero
    elif structure["supply_volume"]:
        p["s"] = state[2] * P_REF
    elif supply is not None:
        p["s"] = supply
    else:
        p["s"] = quasistatic_supply(structure, p, openings(state[0], P), P)
    return p


def _supply_balance(structure: dict, p: dict, p_s, openings_, P):
    """(f, df/dp_s): the pump's flow less the relief's and the valve's at
    supply pressure ``p_s`` (f decreases with p_s), any scalar type."""
    a_plus, a_minus = openings_
    line = "L" if structure["holding"] != "none" else "A"
    band = P["p_full"] - P["p_crack"]
    over = p_s - P["p_crack"]
    relief = P["pump_flow"] * over / band
    balance = P["pump_flow"] - (relief if value_of(over) > 0 else 0.0)
    slope = -P["pump_flow"] / band if value_of(over) > 0 else 0.0 * p_s
    c2 = P["p_lam"] * P["p_lam"]
    edges = [(a_plus, p[line])]
    if structure["acting"] == "double":
        edges.append((a_minus, p["B"]))
    for opening, downstream in edges:
        dp = p_s - downstream
        r = dp * dp + c2
        root = spow(r, 0.25)
        balance = balance - P["K_v"] * opening * dp / root
        slope = slope - P["K_v"] * opening * (0.5 * dp * dp + c2) / (
            r * root)
    return balance, slope


def _float_supply_root(double: bool, p_line: float, p_b: float,
                       a_plus: float, a_minus: float, P) -> float:
    """The root of ``_supply_balance`` on floats: safeguarded Newton on a
    bracket from below every pressure to above the relief's full-flow
    pressure, to 1e-3 Pa."""
    Q, K, c2 = P["pump_flow"], P["K_v"], P["p_lam"] ** 2
    p_crack, band = P["p_crack"], P["p_full"] - P["p_crack"]
    # A line above the supply flows back through the valve: the root can
    # lie below the downstream pressures. Above the relief's full-flow
    # pressure and every downstream one, the relief alone passes more than
    # the pump and no edge flows back: the balance is negative at high.
    low = min(p_line, p_b, 0.0) - 1.0
    high = max(P["p_full"], p_line, p_b) + 1e6
    root = min(max(P["p_full"], low), high)
    for _ in range(100):
        # The balance (_supply_balance) and its slope, written inline
        # (a function per evaluation cost a fifth of the root).
        f, slope = Q, 0.0
        if root > p_crack:
            f -= Q * (root - p_crack) / band
            slope -= Q / band
        if a_plus > 0:
            dp = root - p_line
            r = dp * dp + c2
            r_4 = r ** 0.25
            f -= K * a_plus * dp / r_4
            slope -= K * a_plus * (0.5 * dp * dp + c2) / (r * r_4)
        if double and a_minus > 0:
            dp = root - p_b
            r = dp * dp + c2
            r_4 = r ** 0.25
            f -= K * a_minus * dp / r_4
            slope -= K * a_minus * (0.5 * dp * dp + c2) / (r * r_4)
        if f == 0:
            # Exactly (the relief's full flow with the edge closed): the
            # Newton step would land on the bracket's end and bisect.
            return root
        if f > 0:
            low = root
        else:
            high = root
        step = root - f / slope if slope < 0 else 0.5 * (low + high)
        if abs(step - root) < 1e-3:
            # Converged. (Checked before the bracket: a step that no
            # longer moves the root lands on the bracket's end, and
            # bisecting from there took 30 more evaluations.)
            return step
        if not low < step < high:
            step = 0.5 * (low + high)
        if abs(step - root) < 1e-3 or high - low < 1e-3:
            return step
        root = step
    return root


def has_quasistatic_supply(structure: dict) -> bool:
    """Whether ``structure``'s supply is a pump with no volume of its own,
    whose pressure is a root (``quasistatic_supply``) rather than a
    state or a constant."""
    return structure["supply"] == "pump" and not structure["supply_volume"]


def quasistatic_supply(structure: dict, p: dict, openings_, P):
    """The supply pressure of a pump with no volume of its own (``supply
    volume`` 0): where its flow balances the relief's and the valve's (the
    root of a decreasing function, ``_float_supply_root``); for
    AutoDiffXd, one Newton step from that root carries the derivatives of
    the implicit function (-f_z / f_p) exactly."""
    line = "L" if structure["holding"] != "none" else "A"
    double = structure["acting"] == "double"
    if isinstance(p["A"], float):
        return _float_supply_root(double, p[line], p["B"], *openings_, P)
    numbers = {k: value_of(v) for k, v in P.items()}
    root = _float_supply_root(double, value_of(p[line]), value_of(p["B"]),
                              *(value_of(a) for a in openings_), numbers)
    f, slope = _supply_balance(structure, p, root, openings_, P)
    return root - f / value_of(slope)


def openings(spool, P) -> tuple:
    """(a_plus, a_minus): the valve's openings beyond its overlap for the
    spool position (clamped to [-1, 1])."""
    spool = smin(smax(spool, -1.0), 1.0)
    span = 1 - P["overlap"]
    return (smax(0.0, (spool - P["overlap"]) / span),
            smax(0.0, (-spool - P["overlap"]) / span))


def supply_flows(structure: dict, p: dict, a_plus, P) -> tuple:
    """(the metering edge P -> A's flow, the relief's flow) (m^3/s)."""
    line = "L" if structure["holding"] != "none" else "A"
    metered = orifice(P["K_v"] * a_plus, p["s"] - p[line], P["p_lam"])
    relief = P["pump_flow"] * smax(
        0.0, (p["s"] - P["p_crack"]) / (P["p_full"] - P["p_crack"])) \
        if structure["supply"] == "pump" else 0.0 * metered
    return metered, relief


def rod_force(structure: dict, state, q_dot, P):
    """sigma F on the actuated coordinate: the chambers' push less the
    seals' friction (the module docstring)."""
    x_dot = P["sigma"] * q_dot
    friction = (P["coulomb"] * tanh(x_dot / P["friction_eps"])
                + P["viscous"] * x_dot)
    push = state[4] * P_REF * P["area_a"]
    if structure["acting"] == "double":
        push = push - state[5] * P_REF * P["area_b"]
    return P["sigma"] * (push - friction)


def drive_outputs(structure: dict, state, P, p=None) -> list:
    """The ``OUTPUT_NAMES`` from the state (and the parameters) alone
    (``p``: its ``pressures``, when the caller has them)."""
    if p is None:
        p = pressures(structure, state, P)
    a_plus, a_minus = openings(state[0], P)
    metered, relief = supply_flows(structure, p, a_plus, P)
    supplied = P["pump_flow"] + 0.0 * metered
    if structure["supply"] != "pump":
        supplied = metered
        if structure["acting"] == "double":
            supplied = supplied + orifice(P["K_v"] * a_minus,
                                          p["s"] - p["B"], P["p_lam"])
    return [state[0], p["s"], p["L"], p["A"], p["B"], supplied, relief,
            metered, *(energy * E_REF for energy in state[6:])]


def hydraulic_law(structure: dict, t, state, u, q, q_dot, P,
                  p=None) -> list:
    """The drive's state derivatives for ``structure`` (acting, supply
    type, load holding type, whether a hose bursts) at time ``t``, its
    ``state`` (``STATE_NAMES``), the command ``u`` and the actuated
    coordinate q, q' (any scalar type; P: the parameters by name; ``p``:
    the state's ``pressures``, when the caller has them), every flow
    computed once."""
    x_s, v_s = state[0], state[1]
    single = structure["acting"] == "single"
    pump = structure["supply"] == "pump"
    holding = structure["holding"]
    zero = 0.0 * x_s
    if p is None:
        p = pressures(structure, state, P)
    line = "L" if holding != "none" else "A"
    sigma = P["sigma"]
    x = P["x_0"] + sigma * (q - P["q_0"])
    x_dot = sigma * q_dot
    command = smin(smax(u, -1.0), 1.0)
    omega = P["omega_s"]
    a_plus, a_minus = openings(x_s, P)
    K, p_lam = P["K_v"], P["p_lam"]
    metered, relief = supply_flows(structure, p, a_plus, P)

    # Flows (m^3/s): name -> (flow, from node, to node).
    flows = {"valve_PA": (metered, "s", line)}
    if single:
        dp = p[line] - p["T"]
        flows["lowering"] = (a_minus * P["lowering_flow"] * dp / spow(
            dp**4 + P["p_comp"]**4, 0.25), line, "T")
        flows["piston_leak"] = (P["piston_leakage"] * (p["A"] - p["T"]),
                                "A", "T")
    else:
        flows["valve_AT"] = (orifice(K * a_minus, p[line] - p["T"], p_lam),
                             line, "T")
        flows["valve_PB"] = (orifice(K * a_minus, p["s"] - p["B"], p_lam),
                             "s", "B")
        flows["valve_BT"] = (orifice(K * a_plus, p["B"] - p["T"], p_lam),
                             "B", "T")
        flows["piston_leak"] = (P["piston_leakage"] * (p["A"] - p["B"]),
                                "A", "B")
    if holding != "none":
        drop = p["L"] - p["A"]
        if holding == "check":
            opening = smin(1.0, a_minus / P["pilot_band"])
        else:
            opening = smin(1.0, smax(0.0, (p["A"] + P["cb_ratio"] * p["B"]
                                           - P["cb_setting"])
                                     / P["cb_range"]))
        # One poppet, one flow area: into the chamber the larger of the
        # check's free flow and the piloted opening's, out of it the
        # piloted opening's.
        free = orifice(P["K_hold"], smax(0.0, drop - P["cracking"]), p_lam)
        piloted = orifice(P["K_hold"] * opening, drop, p_lam)
        flows["holding"] = (piloted + smax(0.0, free - smax(piloted, 0.0)),
                            "L", "A")
        flows["seat"] = (P["seat_leak"] * drop, "L", "A")
    if structure["burst"]:
        burst = select(t >= P["burst_time"], 1.0, 0.0)
        flows["burst"] = (orifice(P["burst_area"] * burst, p[line] - p["T"],
                                  p_lam), line, "T")
    if pump:
        flows["relief"] = (relief, "s", "T")
        supplied = P["pump_flow"]
    else:
        supplied = flows["valve_PA"][0] + (
            zero if single else flows["valve_PB"][0])

    inflow = {node: zero for node in "sLAB"}
    for flow, source, target in flows.values():
        if source in inflow:
            inflow[source] = inflow[source] - flow
        if target in inflow:
            inflow[target] = inflow[target] + flow
    area_a, area_b = P["area_a"], P["area_b"]
    hose_in_a = P["hose_a"] if holding == "none" else 0.0
    oil_power = zero

    def rate(node, volume, hose, net):
        nonlocal oil_power
        beta = effective_bulk_modulus(p[node], volume, hose, P)
        dp_dt = beta / volume * net
        oil_power = oil_power + (p[node] - p["T"]) * volume / beta * dp_dt
        return dp_dt / P_REF

    derivatives = [omega * v_s,
                   omega * (command - x_s) - 2 * P["zeta_s"] * omega * v_s,
                   rate("s", P["volume_s"], 0.0, supplied + inflow["s"])
                   if pump and structure["supply_volume"] else zero,
                   rate("L", P["hose_a"], P["hose_a"], inflow["L"])
                   if holding != "none" else zero,
                   rate("A", P["volume_a"] + area_a * x + hose_in_a,
                        hose_in_a, inflow["A"] - area_a * x_dot)]
    derivatives.append(zero if single else rate(
        "B", P["volume_b"] + P["hose_b"] + area_b * (P["stroke"] - x),
        P["hose_b"], inflow["B"] + area_b * x_dot))

    friction = (P["coulomb"] * tanh(x_dot / P["friction_eps"])
                + P["viscous"] * x_dot)

    def loss(names):
        total = zero
        for name in names:
            if name in flows:
                flow, source, target = flows[name]
                total = total + (p[source] - p[target]) * flow
        return total

    rod_power = ((p["A"] - p["T"]) * area_a - (
        zero if single else (p["B"] - p["T"]) * area_b)) * x_dot
    powers = [(p["s"] - p["T"]) * supplied, loss(VALVE_FLOWS),
              loss(("relief",)), loss(HOLDING_FLOWS), friction * x_dot,
              rod_power, oil_power]
    return derivatives + [power / E_REF for power in powers]


_FLOAT_LAWS = {}
_FLOAT_STEPS = {}
_ARRAY_LAWS = {}
"""The laws (``float_laws``), steps (``float_step``) and recording laws
(``array_laws``) written out."""


def _float_parts(structure: dict) -> tuple:
    """(law, outputs, supply_inputs) of ``float_laws``, as functions of
    the scalars ``lift_drake.traced`` writes out."""
    quasistatic = has_quasistatic_supply(structure)

    def nodes(state, p_s, P):
        return pressures(structure, state, P, p_s if quasistatic else None)

    def law(t, state, u, q, q_dot, p_s, P):
        return hydraulic_law(structure, t, state, u, q, q_dot, P,
                             nodes(state, p_s, P))

    def outputs(state, p_s, P):
        return drive_outputs(structure, state, P, nodes(state, p_s, P))

    def supply_inputs(state, P):
        # What quasistatic_supply passes the root (p_s, given, is not
        # read by them).
        p = pressures(structure, state, P, 0.0)
        line = "L" if structure["holding"] != "none" else "A"
        return [p[line], p["B"], *openings(state[0], P)]

    return law, outputs, supply_inputs


_OUTPUTS_ARGUMENTS = [("state", len(STATE_NAMES)), ("p_s", None),
                      ("P", PARAMETERS)]
_SUPPLY_ARGUMENTS = [("state", len(STATE_NAMES)), ("P", PARAMETERS)]
"""``write_out``'s arguments of ``drive_outputs`` and of the quasi-static
supply's inputs (for floats and for arrays alike)."""


def _key(structure: dict, *more) -> tuple:
    return (tuple(sorted(structure.items())), *more)


def float_laws(structure: dict, beta_const: float) -> tuple:
    """(law, outputs, supply_inputs): ``hydraulic_law``, ``drive_outputs``
    and the quasi-static supply's arguments on floats for ``structure``
    and the constant bulk modulus ``beta_const`` (0: the mixture's),
    written out as Python (``lift_drake.traced``: the same operations,
    results equal to the bit, the law in a quarter of the time).
    law(t, state, u, q, q_dot, p_s, P) -> the derivatives, outputs(state,
    p_s, P) -> ``OUTPUT_NAMES`` and supply_inputs(state, P) -> the
    arguments after the first of ``_float_supply_root`` but P; P the
    values in ``PARAMETERS``' order and p_s a quasi-static supply's
    pressure (read by no other supply). Written once for each key in a
    process."""
    key = _key(structure, beta_const)
    if key not in _FLOAT_LAWS:
        law, outputs, supply_inputs = _float_parts(structure)
        state, static = ("state", len(STATE_NAMES)), {
            "P": {"beta_const": beta_const}}
        _FLOAT_LAWS[key] = (
            write_out("hydraulic_law", law, [
                ("t", None), state, ("u", None), ("q", None),
                ("q_dot", None), ("p_s", None), ("P", PARAMETERS)], static),
            write_out("drive_outputs", outputs, _OUTPUTS_ARGUMENTS, static),
            write_out("supply_inputs", supply_inputs, _SUPPLY_ARGUMENTS,
                      static))
    return _FLOAT_LAWS[key]


def array_laws(structure: dict, beta_const: float) -> tuple:
    """(outputs, force, supply_inputs): ``drive_outputs``, ``rod_force``
    and the quasi-static supply's arguments written out for numpy arrays
    (``lift_drake.traced``'s ``arrays``), a recording's samples at once:
    outputs(state, p_s, P) -> ``OUTPUT_NAMES``, force(state, q_dot, P) ->
    [sigma F], supply_inputs(state, P) as ``float_laws``'; state the (n,
    N) states, q_dot and p_s (N,). Written once for each key in a
    process."""
    key = _key(structure, beta_const)
    if key not in _ARRAY_LAWS:
        _, outputs, supply_inputs = _float_parts(structure)
        state, static = ("state", len(STATE_NAMES)), {
            "P": {"beta_const": beta_const}}
        _ARRAY_LAWS[key] = (
            write_out("drive_outputs", outputs, _OUTPUTS_ARGUMENTS, static,
                      arrays=True),
            write_out("rod_force", lambda x, q_dot, P: [rod_force(
                structure, x, q_dot, P)], [
                state, ("q_dot", None), ("P", PARAMETERS)], static,
                arrays=True),
            write_out("supply_inputs", supply_inputs, _SUPPLY_ARGUMENTS,
                      static, arrays=True))
    return _ARRAY_LAWS[key]


def _array_supply_root(double: bool, p_line, p_b, a_plus, a_minus,
                       P) -> np.ndarray:
    """``_float_supply_root`` of every sample at once (numpy arrays of
    the same arguments): the same iteration, each sample's operations
    the float one's, each sample leaving where that one returns."""
    Q, K, c2 = P["pump_flow"], P["K_v"], P["p_lam"] ** 2
    p_crack, band = P["p_crack"], P["p_full"] - P["p_crack"]
    p_line, p_b, a_plus, a_minus = np.broadcast_arrays(
        *(np.asarray(v, float) for v in (p_line, p_b, a_plus, a_minus)))
    low = np.minimum(np.minimum(p_line, p_b), 0.0) - 1.0
    high = np.maximum(np.maximum(P["p_full"], p_line), p_b) + 1e6
    root = np.minimum(np.maximum(P["p_full"], low), high)
    result = root.copy()
    left = np.arange(root.size)          # the samples still iterating

    def edge(opening, downstream, x):
        dp = x - downstream
        r = dp * dp + c2
        r_4 = r ** 0.25
        return (np.where(opening > 0, K * opening * dp / r_4, 0.0),
                np.where(opening > 0, K * opening * (0.5 * dp * dp + c2)
                         / (r * r_4), 0.0))

    with np.errstate(all="ignore"):
        for _ in range(100):
            x = root[left]
            over = x > p_crack
            f = Q - np.where(over, Q * (x - p_crack) / band, 0.0)
            slope = 0.0 - np.where(over, Q / band, 0.0)
            pairs = [(a_plus, p_line)] + ([(a_minus, p_b)] if double else [])
            for opening, downstream in pairs:
                flow, rate = edge(opening[left], downstream[left], x)
                f, slope = f - flow, slope - rate
            lo = np.where(f > 0, x, low[left])
            hi = np.where(f > 0, high[left], x)
            low[left], high[left] = lo, hi
            step = np.where(slope < 0, x - f / slope, 0.5 * (lo + hi))
            converged = np.abs(step - x) < 1e-3
            step = np.where(converged | ((lo < step) & (step < hi)), step,
                            0.5 * (lo + hi))
            done = (f == 0) | converged | (np.abs(step - x) < 1e-3) | (
                hi - lo < 1e-3)
            result[left] = np.where(f == 0, x, step)
            root[left] = step
            left = left[~done]
            if not left.size:
                break
    return result


def float_step(structure: dict, beta_const: float, schedule: tuple):
    """A discrete drive's step on floats (``schedule``: ``substeps``
    Runge-Kutta-Chebyshev steps of ``stages`` of ``hydraulic_law``,
    ``lift_drake.rkc.step``) written out as one Python function
    (``lift_drake.traced``): step(t, state, u, q, q_dot, h, p_s, P,
    P_named) -> the state after the substeps of h, p_s a quasi-static
    supply's pressure at ``state`` and the stages' others
    ``_float_supply_root``'s (which reads P_named, the parameters by
    name). The parameters' own arithmetic is made once instead of at each
    stage; the results equal ``rkc.step`` of the float law to the bit.
    Written once for each key in a process."""
    key = _key(structure, beta_const, tuple(schedule))
    if key not in _FLOAT_STEPS:
        law, _, supply_inputs = _float_parts(structure)
        substeps, stages = schedule
        quasistatic = has_quasistatic_supply(structure)
        root = "_root({0}, {1}, {2}, {3}, {4})"

        def step(t, state, u, q, q_dot, h, p_s, P, P_named):
            given = [p_s]

            def derivatives(x, time):
                supply = given.pop() if given else call(
                    root, *supply_inputs(x, P), P_named) if quasistatic \
                    else p_s
                return law(time, x, u, q, q_dot, supply, P)

            x = state
            for _ in range(substeps):
                x = rkc.step(derivatives, x, t, h, stages)
                t = t + h
            return x

        _FLOAT_STEPS[key] = write_out(
            "hydraulic_step", step, [
                ("t", None), ("state", len(STATE_NAMES)), ("u", None),
                ("q", None), ("q_dot", None), ("h", None), ("p_s", None),
                ("P", PARAMETERS), ("P_named", None)],
            {"P": {"beta_const": beta_const}},
            {"_root": functools.partial(_float_supply_root,
                                        structure["acting"] == "double")})
    return _FLOAT_STEPS[key]


def _values(vector) -> list:
    """A Drake vector's entries as a list: Python floats for a double
    vector (the laws' float path uses Python's math, several times faster
    on floats than on numpy's scalars), the scalars themselves else."""
    return vector.tolist()


@template_system("HydraulicDrive_")
def HydraulicDrive_(T):

    class Impl(LeafSystem_[T], LiftDrive, SteppedOrContinuousState):
        """The hydraulic drive of the module docstring, for any scalar
        type: its laws (``hydraulic_law``) in continuous time, or stepped
        with a discrete model of ``time_step`` (``schedule``: ``substeps``
        Runge-Kutta-Chebyshev steps of ``stages`` each, stable for its
        modes; half a step after the model's, so that each takes the
        other's latest values). Numeric
        parameters ``PARAMETERS``. Ports: inputs ``command`` (the valve's
        opening, [-1, 1]), ``actuator_state``; outputs ``control_force``,
        ``limited_command`` (the command clamped to [-1, 1]),
        ``drive_state`` (``OUTPUT_NAMES``, from the state alone)."""

        label = "hydraulic"
        command_kind = "valve"
        state_names = OUTPUT_NAMES
        faults = ("hose_burst",)
        headline = ("chamber_a_pressure", "chamber A pressure (MPa)", 1e-6)
        # B1, 10 s: 17.7 s on the redundant model (4.5 s with the force).
        cost_factor = 4.0

        def _construct(self, structure: dict, parameters,
                       time_step: float = 0.0, schedule=(1, 2),
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.structure = dict(structure)
            self.schedule = tuple(schedule)
            self.substeps, self.stages = self.schedule
            self._cached_supply = None
            self._parameter_entry = self.DeclareCacheEntry(
                "parameters", ValueProducer(
                    allocate=lambda: AbstractValue.Make((None, None)),
                    calc=self._calc_parameters),
                {self.all_parameters_ticket()})
            self._kept_laws = None
            self.defaults = np.asarray(parameters, float)
            self.DeclareNumericParameter(BasicVector_[T](
                list(self.defaults)))
            # The ports kept: looking one up costs as much as evaluating it.
            self._command = self.DeclareVectorInputPort("command", 1)
            self._actuator = self.DeclareVectorInputPort("actuator_state", 2)
            # Stepped half a step after the plant's updates: each update
            # of the drive takes the plant's latest motion, and the plant
            # the drive's latest force (leapfrog, stable for the oil
            # spring's omega dt < 2; updated together, the explicit
            # coupling grows its oscillation by (omega dt)^2 a step).
            state_ticket = self.declare_state(len(STATE_NAMES), time_step,
                                              self._step, 0.5 * time_step)
            self.DeclareVectorOutputPort(
                "control_force", 1, self._force,
                {state_ticket, self.all_parameters_ticket(),
                 self.all_input_ports_ticket()})
            self.DeclareVectorOutputPort(
                "limited_command", 1, self._limited,
                {self.all_input_ports_ticket()})
            self.DeclareVectorOutputPort(
                "drive_state", len(OUTPUT_NAMES), self._outputs,
                {state_ticket, self.all_parameters_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.structure, other.defaults,
                            other.time_step, other.schedule,
                            converter=converter)

        def _states(self, context):
            return _values(self.state_vector(context).CopyToVector())

        def _calc_parameters(self, context, value) -> None:
            values = _values(context.get_numeric_parameter(0).CopyToVector())
            value.set_value((values, dict(zip(PARAMETERS, values))))

        def _parameters(self, context) -> dict:
            """The parameters by name (from a cache entry of the context,
            computed again when they change: building the dict at every
            call took a tenth of a run)."""
            return self._parameter_entry.Eval(context)[1]

        def _float_laws(self, P) -> tuple:
            """``float_laws`` of this structure at P's bulk modulus and,
            stepped with a discrete model, its ``float_step`` last (the
            last bulk modulus's kept: looking them up costs a fifth of the
            law)."""
            kept = self._kept_laws
            if kept is None or kept[0] != P["beta_const"]:
                laws = float_laws(self.structure, P["beta_const"])
                if self.time_step > 0:
                    laws += (float_step(self.structure, P["beta_const"],
                                        self.schedule),)
                kept = self._kept_laws = (P["beta_const"], laws)
            return kept[1]

        def _inputs(self, context) -> tuple:
            """(values, P, u, q, q_dot): the parameters (in order and by
            name) and the inputs, as the float laws read them."""
            values, P = self._parameter_entry.Eval(context)
            u = _values(self._command.Eval(context))[0]
            q, q_dot = _values(self._actuator.Eval(context))
            return values, P, u, q, q_dot

        def _supply(self, state, P, values) -> float:
            """A quasi-static supply's pressure at ``state`` (floats; 0
            for the other supplies, whose laws written out do not read
            it); the last state's again if it is the same (the derivatives
            and the controller's drive_state at one evaluation: one root
            instead of two)."""
            if not has_quasistatic_supply(self.structure):
                return 0.0
            key = tuple(state[:6])
            cached = self._cached_supply
            if cached is None or cached[0] is not P or cached[1] != key:
                inputs = self._float_laws(P)[2](state, values)
                cached = self._cached_supply = (P, key, _float_supply_root(
                    self.structure["acting"] == "double", *inputs, P))
            return cached[2]

        def _law_of(self, context):
            """law(state, time): the drive's derivatives at the context's
            parameters and inputs (read once, for a step's substeps); on
            floats the law written out (``float_laws``)."""
            values, P, u, q, q_dot = self._inputs(context)
            if T is float:
                written = self._float_laws(P)[0]

                def law(state, time):
                    return written(time, state, u, q, q_dot,
                                   self._supply(state, P, values),
                                   values)
                return law

            def law(state, time):
                return hydraulic_law(self.structure, time, state, u, q,
                                     q_dot, P)
            return law

        def DoCalcTimeDerivatives(self, context, derivatives):
            if self.time_step == 0:          # else: discrete, no states
                derivatives.get_mutable_vector().SetFromVector(
                    self._law_of(context)(self._states(context),
                                          context.get_time()))

        def _step(self, context, discrete_state):
            """The law over one period in ``substeps``
            Runge-Kutta-Chebyshev steps of ``stages`` each
            (``lift_drake.rkc``; ``schedule``: stable), the model's state
            held (the drive and the plant are stepped side by side)."""
            h = self.time_step / self.substeps
            x = self._states(context)
            t = context.get_time()
            if T is float:
                # Written out (float_step): the same operations in one
                # function, the parameters' arithmetic once a step.
                values, P, u, q, q_dot = self._inputs(context)
                x = self._float_laws(P)[3](
                    t, x, u, q, q_dot, h, self._supply(x, P, values),
                    values, P)
            else:
                law = self._law_of(context)
                for _ in range(self.substeps):
                    x = rkc.step(law, x, t, h, self.stages)
                    t += h
            discrete_state.get_mutable_vector().SetFromVector(x)

        def _force(self, context, output):
            q_dot = _values(self._actuator.Eval(context))[1]
            output.SetAtIndex(0, rod_force(
                self.structure, self._states(context), q_dot,
                self._parameters(context)))

        def _limited(self, context, output):
            output.SetAtIndex(0, clamp(self._command.Eval(context)[0],
                                       -1.0, 1.0))

        def _outputs(self, context, output):
            state = self._states(context)
            values, P = self._parameter_entry.Eval(context)
            if T is float:
                output.SetFromVector(self._float_laws(P)[1](
                    state, self._supply(state, P, values), values))
                return
            output.SetFromVector(drive_outputs(self.structure, state, P))

        batched_outputs = ("drive_state", "control_force")

        def batch_outputs(self, context, states, actuator_state,
                          command=None) -> dict:
            """``drive_state`` and ``control_force`` at a continuous
            run's samples, all at once (``array_laws``; a quasi-static
            supply's pressure by ``_array_supply_root``): each sample's
            the ports' value there, to round-off."""
            values, P = self._parameter_entry.Eval(
                self.GetMyContextFromRoot(context))
            outputs, force, supply_inputs = array_laws(
                self.structure, P["beta_const"])
            x = np.asarray(states, float).T
            n = x.shape[1]
            with np.errstate(all="ignore"):
                p_s = np.zeros(n)
                if has_quasistatic_supply(self.structure):
                    p_s = _array_supply_root(
                        self.structure["acting"] == "double",
                        *supply_inputs(x, values), P)
                columns = outputs(x, p_s, values)
                applied = force(x, np.asarray(actuator_state)[:, 1],
                                values)
            return {"drive_state": np.column_stack([
                        np.broadcast_to(c, (n,)) for c in columns]),
                    "control_force": np.broadcast_to(
                        applied[0], (n,))[:, None].copy()}

        @classmethod
        def from_scenario(cls, scenario, time_step: float = 0.0):
            config = scenario.drive.hydraulic.validate()
            return HydraulicDrive(
                structure_of(scenario), parameter_values(config, scenario),
                time_step, schedule(scenario, time_step) if time_step > 0
                else (1, 2))

        def SetParameters(self, context, scenario) -> None:
            self.GetMyMutableContextFromRoot(context) \
                .get_mutable_numeric_parameter(0).SetFromVector(
                    parameter_values(scenario.drive.hydraulic, scenario))

        def SetRestState(self, context, scenario, height: float,
                         force: float) -> None:
            """Valve centred, the chamber's pressure holding ``force`` (eq.
            39 generalized: F / A_A on the cylinder's axis; the seals'
            friction is zero at rest), the line at the same pressure, a
            pump's supply where its relief passes the whole flow (the
            valve is closed), the energies zero."""
            config = scenario.drive.hydraulic
            p_a = scenario.lift.actuator.extension_sign * force \
                / config.cylinder.area_a
            p_s = (config.supply.relief_full_flow
                   if config.supply.type == "pump" else
                   config.supply.pressure)
            state = np.zeros(len(STATE_NAMES))
            state[STATE_NAMES.index("supply_pressure")] = p_s / P_REF
            state[STATE_NAMES.index("line_pressure")] = p_a / P_REF
            state[STATE_NAMES.index("chamber_a_pressure")] = p_a / P_REF
            self.set_state(self.GetMyMutableContextFromRoot(context), state)

        @classmethod
        def fastest_rate(cls, scenario) -> float:
            # The spool: the one fast mode present all along. The nodes'
            # rates (node_rates) are their worst case, an orifice at its
            # laminar slope fully open, which the circuit passes through
            # for moments; elsewhere their relaxation is slower and the
            # error control finds the step (B1_hydraulic on the minimal
            # model: 3,726 steps of RK5 instead of 15,752 capped at the
            # chamber's 4.4e3 1/s, h within 4e-6 m of accuracy 1e-8).
            return float(node_rates(scenario)["spool"])

        @classmethod
        def sizing(cls, scenario, height: float, force: float) -> dict:
            return sizing(scenario, height, force)

        @classmethod
        def dead_band(cls, scenario) -> float:
            return scenario.drive.hydraulic.valve.overlap

        @classmethod
        def force_axis(cls, scenario):
            area = scenario.drive.hydraulic.cylinder.area_a
            return (f"chamber pressure, {1e3 * scenario.drive.hydraulic.cylinder.bore:g} mm bore (MPa)",
                    1e3 / area / 1e6)

        @classmethod
        def warnings(cls, scenario, holding: float, where: float) -> list:
            return speed_warnings(scenario)

        @classmethod
        def check_scenario(cls, scenario) -> None:
            check_scenario(scenario)

    return Impl


HydraulicDrive = HydraulicDrive_[None]


def structure_of(scenario) -> dict:
    """What shapes the drive's laws (``hydraulic_law``)."""
    config = scenario.drive.hydraulic
    return {"acting": config.cylinder.acting, "supply": config.supply.type,
            "supply_volume": config.supply.volume > 0,
            "holding": config.load_holding.type,
            "burst": bool(fault_times(scenario, "hose_burst"))}


def stiffest_bulk_modulus(volume: float, hose: float, P) -> float:
    """Pa: the most ``effective_bulk_modulus`` a volume reaches at any
    pressure: the pure oil's in series with the walls (the mixture's
    stays below the oil's while p < E_l / n, 1 GPa; or the constant)."""
    if P["beta_const"] > 0:
        return P["beta_const"]
    return _with_walls(P["E_l"], volume, hose, P)


def node_rates(scenario) -> dict:
    """1/s: the drive's stiff modes' parts. For each node present (the
    supply volume, the line, chambers A and B), beta / V times the sum of
    the steepest slopes (m^3/(s Pa)) of the flows it has, at its smallest
    volume over the travel and the oil at its stiffest
    (``stiffest_bulk_modulus``): an orifice K a at its laminar K / sqrt(p_l),
    the lowering flow control at Q_lower / p_c, the relief at Q_p / (p_full
    - p_crack), the leakages; of a valve's edges on one node only one is
    open at a time (P -> A or A -> T, the spool on one side), and the load
    holding's poppet is one flow area. That is the diagonal of the
    pressures' Jacobian at its worst. For a counterbalance valve,
    ``pilot``: the norm of the part its pilot adds, which the diagonal
    does not hold (``stiffness``). And ``spool``: the spool's natural
    frequency."""
    config = scenario.drive.hydraulic
    P = dict(zip(PARAMETERS, parameter_values(config, scenario)))
    c, s, h = config.cylinder, config.supply, config.load_holding
    laminar = 1 / math.sqrt(P["p_lam"])
    edge = P["K_v"] * laminar
    inverse_c = {}      # beta / V (Pa/m^3) of each node present

    def node(name, volume, hose, slope):
        inverse_c[name] = stiffest_bulk_modulus(volume, hose, P) / volume
        rates[name] = inverse_c[name] * slope

    rates = {"spool": P["omega_s"]}
    if s.type == "pump" and s.volume > 0:
        node("supply", s.volume, 0.0,
             s.pump_flow / (s.relief_full_flow - s.relief_cracking) + edge)
    # The rod's shortest and longest extension over the travel.
    lift = scenario.lift
    extensions = [P["x_0"] + P["sigma"] * (lift.actuator_position(
        lift.theta_of_height(height)) - P["q_0"])
        for height in (scenario.start_height, lift.physical.final_height)]
    shortest, longest = max(min(extensions), 0.0), min(max(extensions),
                                                       P["stroke"])
    single = c.acting == "single"
    burst = P["burst_area"] * laminar if math.isfinite(P["burst_time"]) \
        else 0.0
    line = (max(edge, P["lowering_flow"] / P["p_comp"]) if single else edge
            ) + burst
    swept_a = c.dead_volume_a + c.area_a * shortest
    if h.type == "none":
        node("chamber_a", swept_a + c.hose_volume_a, c.hose_volume_a,
             line + c.leakage)
    else:
        holding = P["K_hold"] * laminar + h.seat_leakage
        node("line", c.hose_volume_a, c.hose_volume_a, line + holding)
        node("chamber_a", swept_a, 0.0, holding + c.leakage)
    if not single:
        node("chamber_b", c.dead_volume_b + c.hose_volume_b + c.area_b * (
            P["stroke"] - longest), c.hose_volume_b, edge + c.leakage)
    if h.type == "counterbalance":
        # The piloted flow K_h o(p_A + r p_B) g(drop): its opening's ramp
        # adds K_h g / range (r times it for p_B) to the flow's
        # dependence on the pressures, |g| <= sqrt(|drop|), the drop at
        # most the setting and range or the supply's highest: a rank-one
        # term u v^T of norm |C^-1/2 u| |C^-1/2 v| once made symmetric.
        drop = max(h.setting + h.range, s.relief_full_flow
                   if s.type == "pump" else s.pressure)
        k = P["K_hold"] * math.sqrt(drop) / h.range
        pilot_b = 0.0 if single else h.pilot_ratio**2 * inverse_c[
            "chamber_b"]
        rates["pilot"] = k * math.sqrt(
            (inverse_c["line"] + inverse_c["chamber_a"])
            * (inverse_c["chamber_a"] + pilot_b))
    return rates


def stiffness(scenario) -> tuple:
    """(real_rate, spool): what a fixed step must keep stable. real_rate
    (1/s) bounds the pressures' modes: the nodes form an RC network, C p'
    = -G p + ..., C the volumes' positive diagonal, G the orifices'
    symmetric positive semidefinite conductances (each orifice's flow a
    function of the drop across it), so the Jacobian -C^-1 G is similar
    to the symmetric -C^-1/2 G C^-1/2: its eigenvalues are real, <= 0,
    and at most its trace in size, the sum of the nodes' rates
    (``node_rates``; on B1_hydraulic 5.5e3 1/s, the largest eigenvalue
    met on its SAP run 4.9e3; N3_hydraulic 3.3e3 against 2.6e3, where the
    largest node's rate alone, 1.9e3, fell short). A counterbalance
    valve's pilot adds a term E that is not symmetric: the eigenvalues
    then lie within |E| of real ones (Bauer-Fike), and the bound adds
    |E| (``node_rates``' ``pilot``); they stayed real on a lowering run
    (tests/drives/test_hydraulic.py). Left out: the oil stiffening with
    pressure adds d ln(beta_e)/dp p' to each node's diagonal (positive
    while its pressure rises: the rise steepens), a term of the motion,
    not of the orifices: 3e-9 1/Pa at 10 MPa, a few 1/s at the rates met,
    but 1.7e-5 1/Pa near 0 gauge, where a volume filled from the tank's
    pressure rises faster than linearly. spool: the spool's two
    eigenvalues (1/s), roots of s^2 + 2 zeta omega s + omega^2."""
    config = scenario.drive.hydraulic
    rates = node_rates(scenario)
    omega = rates.pop("spool")
    zeta = config.valve.damping_ratio
    root = cmath.sqrt(zeta * zeta - 1.0)
    return (sum(rates.values()),
            (omega * (-zeta + root), omega * (-zeta - root)))


MAX_EVALUATIONS = 100
"""The most evaluations of its law a discrete drive makes per plant
step."""


def schedule(scenario, time_step: float):
    """(substeps, stages): how a drive stepped with a discrete model of
    ``time_step`` steps its law over each of the model's steps, in
    Runge-Kutta-Chebyshev steps (``lift_drake.rkc.schedule`` of
    ``stiffness``: the fewest evaluations that keep its modes stable);
    None if that takes more than ``MAX_EVALUATIONS``."""
    real_rate, spool = stiffness(scenario)
    return rkc.schedule(real_rate, spool, time_step, MAX_EVALUATIONS)


def sizing(scenario, height: float, force: float) -> dict:
    """The chamber pressure that holds ``force`` at ``height`` (|F| /
    A_A), the relief's margin over it, and the flow the plan's speed needs
    there (A_A |dx/dh| v)."""
    from lift_drake.drives import planned_speed, travel_lever

    config = scenario.drive.hydraulic
    area = config.cylinder.area_a
    pressure = abs(force) / area
    flow = area * travel_lever(scenario, height) * planned_speed(scenario)
    return {"pressure": (pressure, "Pa"),
            "relief_margin": (config.supply.relief_cracking - pressure,
                              "Pa"),
            "flow": (flow, "m^3/s")}


def peak_pressure(scenario) -> tuple[float, float]:
    """(the largest holding pressure over the travel, its height)."""
    from lift_drake.design import peak_holding_force

    lift = scenario.lift
    force, where = peak_holding_force(lift, scenario.start_height,
                                      lift.physical.final_height)
    return force / scenario.drive.hydraulic.cylinder.area_a, where


def speed_warnings(scenario) -> list:
    """The plan's speed beyond what the pump's flow gives, with the speed
    it reaches."""
    from lift_drake.drives import planned_speed, travel_lever

    config = scenario.drive.hydraulic
    if config.supply.type != "pump":
        return []
    lift = scenario.lift
    heights = np.linspace(scenario.start_height,
                          lift.physical.final_height, 41)
    levers = [travel_lever(scenario, h) for h in heights]
    k = int(np.argmax(levers))
    reach = config.supply.pump_flow / (config.cylinder.area_a * levers[k])
    wanted = planned_speed(scenario)
    if reach >= wanted:
        return []
    return [f"drive.hydraulic.supply.pump_flow = "
            f"{config.supply.pump_flow:g} m^3/s raises the platform at "
            f"{reach:.3g} m/s at most (at h = {heights[k]:.3g} m), below "
            f"the plan's {wanted:g} m/s: the motion will lag its plan"]


def check_scenario(scenario) -> None:
    """The rod within its stroke; the load held below the relief's
    cracking pressure; a drive stepped with a discrete model stable at
    its step."""
    from lift_drake.models import MODELS

    config = scenario.drive.hydraulic.validate()
    sigma, x_0, q_0, stroke = rod_geometry(config, scenario.lift,
                                           scenario.start_height)
    if not 0 <= x_0 <= stroke:
        raise UserError(
            f"drive.hydraulic: the rod starts at {x_0:.4g} m of its "
            f"{stroke:.4g} m stroke: give a longer cylinder.stroke")
    pressure, where = peak_pressure(scenario)
    limit = config.supply.highest_pressure
    if pressure > limit:
        force = pressure * config.cylinder.area_a
        bore = math.sqrt(4 * force / (math.pi * limit))
        raise UserError(
            f"drive.hydraulic.cylinder.bore = {config.cylinder.bore:g} m "
            f"holds {scenario.lift.inertia.load_mass:g} kg at h = "
            f"{where:.3g} m only at {pressure / 1e6:.4g} MPa, above the "
            f"supply's {limit / 1e6:.4g} MPa: a bore of at least "
            f"{bore:.4g} m holds it there")
    if MODELS.get(scenario.model).is_discrete and \
            schedule(scenario, scenario.plant.time_step) is None:
        real_rate, spool = stiffness(scenario)
        raise UserError(
            f"drive.hydraulic is too stiff for plant.time_step = "
            f"{scenario.plant.time_step:g} s: its volumes' modes (up to "
            f"{real_rate:.4g} 1/s) and its spool's ("
            f"{abs(spool[0]):.4g} rad/s) need more than {MAX_EVALUATIONS} "
            "evaluations a step (which hold volumes' modes up to "
            f"{rkc.largest_rate(scenario.plant.time_step, MAX_EVALUATIONS):.4g}"
            " 1/s): give a larger volume or a softer orifice "
            "(valve or load holding nominal_flow, laminar_pressure) or a "
            "smaller plant.time_step; "
            "continuous models have no such limit")


@dataclass
class HydraulicPoint:
    """The drive holding the lift at rest at one height, valve centred
    (``operating_point``)."""

    height: float
    """m."""
    extension: float
    """m: the rod's x."""
    pressure: float
    """Pa: chamber A's, the holding force over A_A (eq. 39 generalized)."""
    bulk_modulus: float
    """Pa: beta_e of chamber A at that pressure."""
    oil_stiffness: float
    """N/m: the oil springs on the rod, beta (A_A^2 / V_A + A_B^2 / V_B)
    (single-acting: the first term)."""
    lift_stiffness: float
    """N/m: the lift's own stiffness at the rod at that force, k / G^2
    with k eq. 71's stiffness for k_c = 0 (negative: the lift alone
    falls) and G = dx/dtheta."""
    mass: float
    """kg: the lift's equivalent inertia reflected to the rod, I_e / G^2
    (eq. 48)."""
    chamber_volume: float
    """m^3: V_A (dead and swept; the line is shut off by the load-holding
    valve, or part of it)."""

    @property
    def natural_frequency(self) -> float:
        """rad/s: sqrt((oil + lift stiffness) / mass), the hydraulic
        resonance (Merritt's omega_h^2 = beta A^2 / (V m) with the lift's
        own stiffness added)."""
        return math.sqrt((self.oil_stiffness + self.lift_stiffness)
                         / self.mass)


def operating_point(scenario, height: float) -> HydraulicPoint:
    """The hydraulic drive of ``scenario`` holding its lift at rest at
    ``height``, in closed form (no Drake system): what its linearization
    must give."""
    from lift_drake.design import (equilibrium_force_at_height,
                                   equivalent_inertia, linearize_at)

    config = scenario.drive.hydraulic
    lift = scenario.lift
    c = config.cylinder
    sigma, x_0, q_0, stroke = rod_geometry(config, lift,
                                           scenario.start_height)
    theta = lift.theta_of_height(height)
    q, dq = lift.actuator.kinematics(lift, theta)
    x = x_0 + sigma * (q - q_0)
    G = sigma * dq                                  # dx/dtheta
    force = sigma * equilibrium_force_at_height(lift, height)
    p_a = force / c.area_a
    hose = c.hose_volume_a if config.load_holding.type == "none" else 0.0
    volume_a = c.dead_volume_a + c.area_a * x + hose
    P = dict(zip(PARAMETERS, parameter_values(config, scenario)))
    beta = float(effective_bulk_modulus(float(p_a), volume_a, hose, P))
    oil = beta * c.area_a**2 / volume_a
    if c.acting == "double":
        volume_b = c.dead_volume_b + c.hose_volume_b + c.area_b * (
            stroke - x)
        beta_b = float(effective_bulk_modulus(0.0, volume_b, c.hose_volume_b,
                                              P))
        oil += beta_b * c.area_b**2 / volume_b
    open_loop = linearize_at(lift, theta, 0.0, 0.0)
    return HydraulicPoint(
        height=height, extension=x, pressure=p_a, bulk_modulus=beta,
        oil_stiffness=oil, lift_stiffness=open_loop.stiffness / G**2,
        mass=equivalent_inertia(lift, theta) / G**2,
        chamber_volume=volume_a)
