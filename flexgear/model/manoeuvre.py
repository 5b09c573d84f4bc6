"""What the gearbox is asked to do: engine excitation, drag, load, shifts; solver
settings. SI units (rad/s, N·m, s)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class EngineExcitation:
    """Drive of the input shaft ``shaft``.

    mode "speed": the shaft angle is prescribed, θ(t) = Ω t − a/(nΩ)² sin(nΩ t),
    so that θ̇ = Ω − a/(nΩ) cos(nΩt) and θ̈ = a sin(nΩt) (seed 001: a = 400, 1000,
    1400 rad/s² at order n = 2). mode "torque": T(t) = T0 + T_a sin(nΩ t) with Ω
    the mean speed (initial speed).
    mean_speed Ω [rad/s], order n [-], acceleration_amplitude a [rad/s²],
    mean_torque T0 [N·m], torque_amplitude T_a [N·m].

    speed_profile: ((t_0 = 0, Ω_0), (t_1, Ω_1), ...) [s, rad/s] — speed mode only: the
    mean speed Ω(t) follows this piecewise-linear table (constant after its last
    point) and mean_speed = Ω_0. Empty: Ω(t) = mean_speed.

    inertia [kg·m²]: the engine's rotating inertia (crank train, flywheel) on the
    input shaft's front end — torque mode only (a prescribed speed makes it moot).
    """

    shaft: str
    mode: Literal["speed", "torque"]
    mean_speed: float
    order: float = 2.0
    acceleration_amplitude: float = 0.0
    mean_torque: float = 0.0
    torque_amplitude: float = 0.0
    speed_profile: tuple[tuple[float, float], ...] = ()
    inertia: float = 0.0


@dataclass(frozen=True)
class Clutch:
    """Dry clutch between the speed-prescribed engine and the input shaft: a friction
    interface (engine flywheel → clutch disc) in series with the disc's torsion damper
    (disc → input shaft).

    Friction torque on the disc T = C e(t) tanh((ω_e − ω_d)/ω_s) (the regularised
    Coulomb law of the friction synchronizer, physics.md §7 style tanh); e(t) ∈ [0, 1]
    is the engagement the shift schedule ramps: at every shift at t_s > 0 it falls
    linearly to 0 over [t_s − open_time, t_s], the synchronizers swap at t_s, and it
    rises again over [t_s + hold_time, t_s + hold_time + close_time].

    capacity C [N·m], slip_speed ω_s [rad/s], disc_inertia [kg·m²],
    damper_stiffness [N·m/rad], damper_damping [N·m·s/rad], open_time, hold_time,
    close_time [s].
    """

    capacity: float
    slip_speed: float = 0.5
    disc_inertia: float = 0.01
    damper_stiffness: float = 3000.0
    damper_damping: float = 2.0
    open_time: float = 0.1
    hold_time: float = 0.1
    close_time: float = 0.3


@dataclass(frozen=True)
class Vehicle:
    """The vehicle behind the output shaft ``shaft``: an inertia (vehicle mass × wheel
    radius², reflected to that shaft) on a drive-shaft spring-damper, resisted by the
    road load T = T0 tanh(ω/ω_s) + c_v ω (the drag law of physics.md §7, against the
    ground), so that the car can stand still (idle) and be accelerated.

    inertia [kg·m²], driveshaft_stiffness [N·m/rad], driveshaft_damping
    [N·m·s/rad], rolling_torque T0 [N·m], smoothing_speed ω_s [rad/s], viscous c_v
    [N·m·s/rad]; wheel_radius [m] (optional: the vehicle's road speed, e.g. for a
    fatigue life in km).
    """

    shaft: str
    inertia: float
    driveshaft_stiffness: float = 2.0e4
    driveshaft_damping: float = 50.0
    rolling_torque: float = 0.0
    smoothing_speed: float = 0.5
    viscous: float = 0.0
    wheel_radius: float | None = None


@dataclass(frozen=True)
class DragTorque:
    """Drag on a gear (physics.md §7): T = T0 tanh-like(ω/ω_s) + c_v ω, opposing ω.

    constant T0 [N·m], smoothing_speed ω_s [rad/s], viscous c_v [N·m·s/rad].
    reference "shaft": ω is the speed relative to the gear's shaft (needle bearing,
    default for loose gears); "ground": the absolute speed (default for fixed gears).
    """

    gear: str
    constant: float = 0.0
    smoothing_speed: float = 1.0
    viscous: float = 0.0
    reference: Literal["shaft", "ground"] = "shaft"


@dataclass(frozen=True)
class LoadTorque:
    """Resisting torque [N·m] (≥ 0 opposes the shaft's nominal rotation), ramped
    linearly from 0 over ramp_time [s] (0 = applied at once); inertia [kg·m²] of the
    driven machine, rigidly on the output shaft's rear end."""

    shaft: str
    torque: float
    ramp_time: float = 0.0
    inertia: float = 0.0


@dataclass(frozen=True)
class ShiftEvent:
    """From ``time`` [s] on, exactly the loose gears in ``engaged`` are locked by
    their synchronizers (empty tuple = neutral)."""

    time: float
    engaged: tuple[str, ...]


@dataclass(frozen=True)
class Manoeuvre:
    """engine None: nothing drives the gearbox (used for shaft-alone modes; a
    case file always has an [engine])."""

    engine: EngineExcitation | None
    load: LoadTorque | None
    drags: tuple[DragTorque, ...]
    shifts: tuple[ShiftEvent, ...]  # sorted by time; the first at t = 0
    clutch: Clutch | None = None
    vehicle: Vehicle | None = None

    @property
    def output_shaft(self) -> str | None:
        """The shaft the load or the vehicle acts on (None: neither)."""
        if self.load is not None:
            return self.load.shaft
        return self.vehicle.shaft if self.vehicle is not None else None


@dataclass(frozen=True)
class SolverSettings:
    """end_time [s], step_size h [s], output_period [s] (sensor write period),
    integrator "generalized_alpha" | "trapezoidal", spectral_radius ρ∞ [-],
    newton_tolerance: Newton's relative tolerance. 1e-5: in a loaded spur pair with
    time-varying stiffness the mesh-force history stays within 0.09 % of its
    fluctuation (std) of the 1e-8 solution, at a third of the iterations
    (benchmarks/README.md); 1e-4 would be 1.1 %."""

    end_time: float = 0.1
    step_size: float = 1.0e-5
    output_period: float = 1.0e-4
    integrator: Literal["generalized_alpha", "trapezoidal"] = "generalized_alpha"
    spectral_radius: float = 0.8
    newton_tolerance: float = 1.0e-5
    mesh_size: float | None = None  # modal model: Tet10 element size [m] (None: a quarter of the smallest outer diameter)
    fixed_interface_modes: int = 20  # modal model: fixed-interface modes per shaft
    # modal superelement: keep only modes below this frequency [Hz] and condense the
    # bearing-only rings (builders/shafts/modal.condense_rings); None: every mode, every ring
    fixed_interface_cutoff: float | None = None
    modal_formulation: Literal["superelement", "ffrf"] = "superelement"  # modal model: how the CB shaft enters Exudyn
    # equivalent model: longest rigid segment [m]; the stations between attachments are
    # subdivided so that no segment is longer (0: stations at attachments only, as
    # seed 000). 25 mm: convergence study in builders/equivalent.py
    max_segment_length: float = 0.025
    # Timoshenko shear coefficient of the beam shafts: "hutchinson" (2001) or "cowper" (1966)
    shear_coefficient: Literal["hutchinson", "cowper"] = "hutchinson"
