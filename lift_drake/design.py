"""Statics, linearization and feedback-gain design (Sections 4.2 and 4.4).

All functions take the paper's parameters (``LiftParameters``) and work in
closed form; ``lift_drake.models.minimal`` gives the same answers through
Drake's ``Linearize``, which the tests compare against these formulas.
"""

import math
from dataclasses import dataclass

import numpy as np

from lift_drake.parameters import LiftParameters, check_angle


def equilibrium_force(params: LiftParameters, theta: float) -> float:
    """F_c = -m_e g cot(theta), eq. (39): the constant roller force that holds
    the lift at rest at bar angle ``theta`` (negative: it pushes A toward O).
    For any actuator, F = m_e g L cos(theta) / (dq/dtheta), q its
    coordinate (the roller's dq/dtheta = -L sin(theta) gives eq. 39)."""
    check_angle("theta", theta)
    J = params.actuator.kinematics(params, theta)[1]
    return params.m_e * params.g * params.L * math.cos(theta) / J


def equilibrium_force_at_height(params: LiftParameters, height: float) -> float:
    """Eq. (39) at the platform height ``height`` (theta = asin(h / L))."""
    return equilibrium_force(params, params.theta_of_height(height))


def peak_holding_force(params: LiftParameters, low: float, high: float,
                       points: int = 101) -> tuple[float, float]:
    """(largest |F| of eq. 39 over the heights from ``low`` to ``high``,
    the height where it is): what the actuator must hold the lift with
    anywhere on its way. The roller's is at the lowest height; a
    cylinder's can peak in between, so the range is sampled (its ends
    included)."""
    heights = np.linspace(min(low, high), max(low, high), points)
    forces = [abs(equilibrium_force_at_height(params, h)) for h in heights]
    k = int(np.argmax(forces))
    return float(forces[k]), float(heights[k])


def initial_force(params: LiftParameters) -> float:
    """F_0: eq. (39) at theta_0."""
    return equilibrium_force(params, params.theta_0)


def final_force(params: LiftParameters) -> float:
    """F_e: eq. (39) at theta_e."""
    return equilibrium_force(params, params.theta_e)


def equivalent_inertia(params: LiftParameters, theta: float) -> float:
    """I_e(theta), eq. (48) (``models.minimal.equivalent_inertia``)."""
    from lift_drake.models.minimal import equivalent_inertia as inertia

    return inertia(params, math.cos(theta), math.sin(theta))


@dataclass
class Linearization:
    """Coefficients of eq. (68): I_e th'' + sigma_e th' + k_e th = 0 at theta_e."""

    inertia: float
    """I-bar_e (kg m^2), eq. (69)."""
    damping: float
    """sigma-bar_e (N m s/rad), eq. (70)."""
    stiffness: float
    """k-bar_e (N m/rad), eq. (71)."""

    @property
    def poles(self) -> np.ndarray:
        """Roots of I s^2 + sigma s + k (rad/s), sorted by real part."""
        roots = np.roots([self.inertia, self.damping, self.stiffness])
        return np.sort_complex(roots.astype(complex))

    @property
    def natural_frequency(self) -> float:
        """f_n = sqrt(k / I) / (2 pi) (Hz), eq. (74); NaN when k <= 0."""
        if self.stiffness <= 0:
            return float("nan")
        return math.sqrt(self.stiffness / self.inertia) / (2 * math.pi)

    @property
    def damping_ratio(self) -> float:
        """xi = sigma / (2 sqrt(k I)), eq. (75); NaN when k <= 0."""
        if self.stiffness <= 0:
            return float("nan")
        return self.damping / (2 * math.sqrt(self.stiffness * self.inertia))


def linearize_at(params: LiftParameters, theta_e: float,
                 k_c: float, sigma_c: float) -> Linearization:
    """Eqs. (69)-(71): the loop closed with the PD law of eq. (63), linearized
    about the equilibrium ``theta_e``. With k_c = sigma_c = 0 it is the open
    loop, whose stiffness -m_e g L / sin(theta_e) is negative (unstable)."""
    check_angle("theta_e", theta_e)
    L, s = params.L, math.sin(theta_e)
    # The PD acts on the actuated coordinate q, dq/dtheta = J: for the
    # roller J = -L sin, and these are eqs. (70)-(71) as printed. In
    # general k = -(m_e g L sin + F_e dJ/dtheta) + k_c J^2 and the roller
    # guides' dampers stay on s.
    J = params.actuator.kinematics(params, theta_e)[1]
    F_e = equilibrium_force(params, theta_e)
    stiffness = (-(params.m_e * params.g * L * s
                   + F_e * params.actuator.jacobian_rate(params, theta_e))
                 + k_c * J**2)
    damping = params.sigma_e * L**2 * s**2 + sigma_c * J**2
    return Linearization(equivalent_inertia(params, theta_e), damping,
                         stiffness)


@dataclass
class LoopMargins:
    """Stability margins of the PD loop at theta_e (closed form)."""

    gain_margin_low: float
    """The loop gain may drop to this factor before the closed loop's
    stiffness (eq. 71) turns negative; it may rise without bound."""
    phase_margin: float
    """deg, at the crossover |L(j w_c)| = 1."""
    crossover_frequency: float
    """w_c (rad/s)."""


def closed_form_margins(params: LiftParameters, k_c: float,
                        sigma_c: float) -> LoopMargins:
    """The margins of the loop of eqs. (68)-(71) broken at the roller
    force. With a = L^2 sin^2(theta_e) and the open loop's I, sigma_o =
    sigma_e a, k_o (eqs. 69-71 with k_c = sigma_c = 0; k_o < 0):

        L(s) = a (k_c + sigma_c s) / (I s^2 + sigma_o s + k_o).

    Scaling L by K keeps the loop stable while k_o + K k_c a > 0, so the
    lower gain margin is -k_o / (k_c a); Im L(j w) vanishes only at w = 0,
    so there is no upper one. |L(j w)| = 1 is the quadratic in w^2

        I^2 w^4 + (sigma_o^2 - 2 I k_o - a^2 sigma_c^2) w^2
                + k_o^2 - a^2 k_c^2 = 0,

    and the phase margin is 180 deg + arg L(j w_c)."""
    theta_e = params.theta_e
    a = params.actuator.kinematics(params, theta_e)[1]**2    # J^2
    open_loop = linearize_at(params, theta_e, 0.0, 0.0)
    I, sigma_o, k_o = open_loop.inertia, open_loop.damping, \
        open_loop.stiffness
    roots = np.roots([I**2, sigma_o**2 - 2 * I * k_o - a**2 * sigma_c**2,
                      k_o**2 - a**2 * k_c**2])
    squares = [r.real for r in roots if abs(r.imag) < 1e-9 * abs(r)
               and r.real > 0]
    w = math.sqrt(max(squares))
    L = a * (k_c + 1j * sigma_c * w) / (k_o - I * w**2 + 1j * sigma_o * w)
    phase = math.degrees(np.angle(L))
    return LoopMargins(gain_margin_low=-k_o / (k_c * a),
                       phase_margin=(phase + 360.0) % 360.0 - 180.0,
                       crossover_frequency=w)


def design_gains(params: LiftParameters, natural_frequency: float,
                 damping_ratio: float) -> tuple[float, float]:
    """(k_c, sigma_c) that give the loop linearized at theta_e the requested
    natural frequency (Hz) and damping ratio: eqs. (72)-(75)."""
    theta_e = params.theta_e
    inertia = equivalent_inertia(params, theta_e)
    k_bar = 4 * math.pi**2 * inertia * natural_frequency**2          # (74)
    sigma_bar = 2 * math.sqrt(k_bar * inertia) * damping_ratio        # (75)
    # Eqs. (72)-(73) solved from linearize_at for any actuator: for the
    # roller k_c = k/(L^2 sin^2) + m_e g csc (1 + cot^2) / L and sigma_c =
    # sigma/(L^2 sin^2) - sigma_e, as printed.
    open_loop = linearize_at(params, theta_e, 0.0, 0.0)
    J = params.actuator.kinematics(params, theta_e)[1]
    k_c = (k_bar - open_loop.stiffness) / J**2                        # (72)
    sigma_c = (sigma_bar - open_loop.damping) / J**2                  # (73)
    return k_c, sigma_c


def feedback_gains(params: LiftParameters) -> tuple[float, float]:
    """The (k_c, sigma_c) in force: the explicit ``params.control`` gains
    where given, else those designed from its f_n and xi (eqs. 72-75)."""
    control = params.control
    designed = design_gains(params, control.natural_frequency,
                            control.damping_ratio)
    k_c = designed[0] if control.proportional_gain is None \
        else control.proportional_gain
    sigma_c = designed[1] if control.derivative_gain is None \
        else control.derivative_gain
    return k_c, sigma_c


@dataclass
class DesignSummary:
    """What Section 4 computes for one set of parameters."""

    theta_0: float
    theta_e: float
    s_0: float
    s_e: float
    F_0: float
    F_e: float
    linearization: Linearization
    k_c: float
    sigma_c: float
    cylinder_lengths: tuple | None = None
    """(l_0, l_e) of a cylinder actuator; None for the roller."""
    paper_geometry: bool = True
    """The paper's geometry and heights (Tables 1-2), whose angles and
    roller positions Table 3 lists; False: a lift of the user's, whose
    values are computed the same way but are not the paper's."""

    def to_text(self) -> str:
        lin = self.linearization
        poles = ", ".join(f"{p.real:.4f}" if p.imag == 0
                          else f"{p.real:.4f}{p.imag:+.4f}j"
                          for p in lin.poles)
        start, end = (("Table 3", "Table 3") if self.paper_geometry
                      else ("at h_0", "at h_e"))
        rows = [
            ("theta_0", self.theta_0, "rad", start),
            ("theta_e", self.theta_e, "rad", end),
            ("s_0", self.s_0, "m", start),
            ("s_e", self.s_e, "m", end),
        ]
        if self.cylinder_lengths is not None:
            rows += [(name, value, "m", "cylinder length")
                     for name, value in zip(("l_0", "l_e"),
                                            self.cylinder_lengths)]
        rows += [
            ("F_0", self.F_0, "N", "eq. 39"),
            ("F_e", self.F_e, "N", "eq. 39"),
            ("I-bar_e closed loop", lin.inertia, "kg m^2", "eq. 69"),
            ("sigma-bar_e closed loop", lin.damping, "N m s/rad", "eq. 70"),
            ("k-bar_e closed loop", lin.stiffness, "N m/rad", "eq. 71"),
            ("k_c", self.k_c, "N/m", "eqs. 72, 74"),
            ("sigma_c", self.sigma_c, "N s/m", "eqs. 73, 75"),
            ("f_n (closed loop)", lin.natural_frequency, "Hz", "eq. 74"),
            ("xi (closed loop)", lin.damping_ratio, "-", "eq. 75"),
        ]
        lines = ["Design summary (paper Section 4)"]
        lines += [f"  {name:<22s} {value:>14.6g}  {unit:<10s} ({ref})"
                  for name, value, unit, ref in rows]
        lines.append(f"  {'closed-loop poles':<22s} {poles} rad/s")
        return "\n".join(lines)


def design_summary(params: LiftParameters) -> DesignSummary:
    """The design summary of Section 4 with the gains in force."""
    k_c, sigma_c = feedback_gains(params)
    return DesignSummary(
        theta_0=params.theta_0, theta_e=params.theta_e,
        s_0=params.s_0, s_e=params.s_e,
        F_0=initial_force(params), F_e=final_force(params),
        linearization=linearize_at(params, params.theta_e, k_c, sigma_c),
        k_c=k_c, sigma_c=sigma_c,
        cylinder_lengths=((params.actuator_initial, params.actuator_final)
                          if params.actuator.type == "cylinder" else None),
        paper_geometry=(params.geometry == LiftParameters().geometry
                        and params.physical == LiftParameters().physical))


STATICS_COLUMNS = ("height", "theta", "actuator_position", "stroke",
                   "lever", "holding_force", "open_loop_stiffness",
                   "e_folding_time")
"""The keys of a ``statics_table`` row, in the CSV's order."""


def statics_table(params: LiftParameters, heights) -> list[dict]:
    """For each platform height: bar angle, the actuated coordinate q (the
    roller's s or the cylinder's length l), the stroke q - q_0 from h_0,
    the lever dq/dtheta, the holding force of eq. (39) (any number of
    stages, either actuator) and the open-loop stiffness of eq. (71)
    (k_c = 0): what an actuator must deliver over the stroke, and how
    unstable each equilibrium is without feedback."""
    rows = []
    q_0 = params.actuator_initial
    for h in heights:
        theta = params.theta_of_height(h)
        open_loop = linearize_at(params, theta, 0.0, 0.0)
        q, lever = params.actuator.kinematics(params, theta)
        rows.append({
            "height": h, "theta": theta, "actuator_position": float(q),
            "stroke": float(q - q_0), "lever": float(lever),
            "holding_force": equilibrium_force(params, theta),
            "open_loop_stiffness": open_loop.stiffness,
            "e_folding_time": math.sqrt(open_loop.inertia
                                        / -open_loop.stiffness)})
    return rows


def statics_text(rows, q: str = "s") -> str:
    """The table of ``statics_table`` rows (``q``: the actuated
    coordinate's name, ``Actuation.symbol``)."""
    lines = [f"   h (m)   theta (rad)    {q} (m)  stroke (m)  d{q}/dtheta (m)"
             "   F eq.39 (N)   k_open, no feedback (N m/rad)   e-folding (s)"]
    for r in rows:
        lines.append(f"{r['height']:8.3f} {r['theta']:12.4f} "
                     f"{r['actuator_position']:9.4f} {r['stroke']:11.4f} "
                     f"{r['lever']:15.4f} {r['holding_force']:13.6g}"
                     f" {r['open_loop_stiffness']:31.6g}"
                     f" {r['e_folding_time']:15.4f}")
    return "\n".join(lines)


def statics_csv(rows, extra: dict | None = None) -> str:
    """The rows as CSV (``STATICS_COLUMNS`` and the ``extra`` columns, a
    drive's: name -> unit; SI units)."""
    columns = [*STATICS_COLUMNS, *(extra or {})]
    lines = [",".join(columns)]
    lines += [",".join(f"{r[c]:.9g}" for c in columns) for r in rows]
    return "\n".join(lines) + "\n"
