"""Typed, frozen vehicle parameters (thesis chapter 4), built from YAML by ``config.vehicle_file``.

:class:`Vehicle` is what a loaded vehicle file gives: these parameters and its tyre.

Every field states its unit. Positions are in the thesis's datum frame Fr1
(4.2.5): origin on the ground 0.5 m behind the rear axle at design ride height,
ISO 8855 axes (x forward, y left, z up).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from dil_app.errors import ConfigError
from dil_app.schema import build, quantity
from dil_app.vehicle.tire_params import TireParams

Vec3 = tuple[float, float, float]
Curve = tuple[tuple[float, float], ...]

# Plausible ranges (each field states its own beside it): wide enough for an FSAE car and a
# road car, narrow enough that nonsense (1e300 kg, 1e-300 kg m^2) is refused, not simulated.
ENGINE_RPM_MAX = 30000.0  # [rpm] F1 engines peaked near 19000; bike and EV motors below ~20000
ENGINE_TORQUE_MAX = 5000.0  # [N m] at the crank: FSAE 55 (figure 4.2), road cars 150-900, trucks ~3000
DRIVELINE_INERTIA_MAX = 10.0  # [kg m^2] each driveline part: FSAE 1e-3..2e-2 (table 4.3), a road car's ~0.1
BODY_MASS_MIN = 20.0  # [kg] the sprung body: FSAE ~200 kg (table 4.5); below ~20 kg it is not a car's
BODY_INERTIA_MIN = 0.1  # [kg m^2] the sprung body, each axis: FSAE 29.3 roll .. 110.7 yaw (table 4.5)


@dataclass(frozen=True)
class MassBody:
    """A rigid mass: ``mass`` [kg], ``cg`` in Fr1 [m], principal ``inertia`` about its CG [kg m^2]."""

    # plausible ranges, outside which a file is refused (nonsense such as 1e300 kg, not a car):
    # an FSAE car's body is ~200 kg, a road car's up to ~3000; 0 for a driver left out
    mass: float = quantity("kg", ge=0.0, le=5000.0)
    cg: Vec3 = quantity("m", ge=-10.0, le=10.0, doc="Fr1 origin: 0.5 m behind the rear axle; a car is < 6 m long")
    # FSAE body 29-111 (table 4.5), a road car's yaw up to ~4000; 0 = a point mass
    inertia: Vec3 = quantity("kg m^2", ge=0.0, le=1.0e4, default=(0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Geometry:
    """Wheelbase, front and rear track [m] and rear-axle position in Fr1 [m]."""

    wheelbase: float = quantity("m", ge=0.5, le=6.0, doc="FSAE >= 1.525 m (rules), a long road car ~3.5")
    track_front: float = quantity("m", ge=0.3, le=3.0, doc="FSAE ~1.2 m, a road car ~1.6")
    track_rear: float = quantity("m", ge=0.3, le=3.0, doc="as track_front")
    rear_axle_x: float = quantity("m", ge=-10.0, le=10.0, doc="rear axle position in Fr1 (0.5 m by its definition)")


@dataclass(frozen=True)
class Corner:
    """Unsprung mass of one corner: the wheel (rim, tire, hub, brake) and the carrier."""

    # FSAE 11-12 kg (table 4.5), a road car's wheel and tire ~20-30, a truck's ~100
    wheel_mass: float = quantity("kg", gt=0.0, le=200.0)
    wheel_inertia: Vec3 = quantity("kg m^2", ge=0.0, le=100.0,
                                   doc="Ixx, Iyy, Izz of the wheel (Izz adds to the car's yaw inertia)")
    # FSAE 0.42 (table 4.3), a road car ~1-2; below 0.01 (a kart wheel ~0.03) the wheel
    # speed's time constant is far below the 1 ms step
    spin_inertia: float = quantity("kg m^2", ge=0.01, le=100.0,
                                   doc="everything turning with the wheel: rim, tire, hub, rotor, CV joint")
    carrier_mass: float = quantity("kg", ge=0.0, le=200.0, doc="FSAE 1-2 kg, a road car's knuckle ~10")
    carrier_inertia: Vec3 = quantity("kg m^2", ge=0.0, le=100.0)


@dataclass(frozen=True)
class AxleSuspension:
    """Suspension of one axle: rates [N/m], damping [N s/m], static alignment [deg], travel [m]."""

    # FSAE 20-28 kN/m (4.2.6), a road car ~20-40, a downforce racer up to ~300
    wheel_rate: float = quantity("N/m", ge=500.0, le=1.0e6)
    damper_bump: float = quantity("N s/m", ge=0.0, le=1.0e5, doc="FSAE ~1.2-1.9 kN s/m, a road car ~2-5")
    damper_rebound: float = quantity("N s/m", ge=0.0, le=1.0e5, doc="as damper_bump")
    static_camber: float = quantity("deg", ge=-10.0, le=10.0, doc="negative = top of the wheel leans inward")
    static_toe: float = quantity("deg", ge=-5.0, le=5.0, doc="positive = toe-in")
    bump_travel: float = quantity("m", gt=0.0, le=0.5, doc="FSAE ~25 mm, a road car ~80, off-road ~300")
    rebound_travel: float = quantity("m", gt=0.0, le=0.5, doc="as bump_travel")
    bump_stop_rate: float = quantity("N/m", ge=1.0e3, le=1.0e7, doc="~10x the wheel rate (200 kN/m shipped)")


@dataclass(frozen=True)
class Suspension:
    """Front and rear axle suspensions."""

    front: AxleSuspension
    rear: AxleSuspension


@dataclass(frozen=True)
class TireScaling:
    """Overrides of the .tir scaling factors (None keeps the file's value)."""

    # 1 = the fit; 0 switches a term off; a road or test-rig correction is ~0.5-1.5, and
    # 10x (a friction of ~15 on this tire) is no tire (tire_params.SCALING_RANGE)
    LMUX: float | None = quantity("-", ge=0.0, le=10.0, default=None)
    LMUY: float | None = quantity("-", ge=0.0, le=10.0, default=None)
    LKX: float | None = quantity("-", ge=0.0, le=10.0, default=None)
    LKY: float | None = quantity("-", ge=0.0, le=10.0, default=None)
    LFZO: float | None = quantity("-", gt=0.0, le=10.0, default=None)
    LTR: float | None = quantity("-", ge=0.0, le=10.0, default=None)
    LRES: float | None = quantity("-", ge=0.0, le=10.0, default=None)

    def overrides(self) -> dict[str, float]:
        """Return the scaling factors that are set, by .tir name (e.g. ``{"LMUX": 0.9}``)."""
        return {k: v for k, v in self.__dict__.items() if v is not None}


@dataclass(frozen=True)
class Tires:
    """Tires: the .tir file, its scaling overrides and vertical damping [N s/m]."""

    file: str = quantity("", doc=".tir property file, relative to the vehicle file")
    scaling: TireScaling = field(default_factory=TireScaling)
    vertical_damping: float = quantity("N s/m", ge=0.0, le=1.0e4, default=50.0,
                                       doc="a slick's carcass ~50-500 N s/m")


@dataclass(frozen=True)
class Engine:
    """Engine: torque curves [rpm, N m] at full and zero throttle, speeds [rpm], inertia [kg m^2]."""

    # points [rpm, N m]: speeds 0..ENGINE_RPM_MAX, torques within +-ENGINE_TORQUE_MAX (validate)
    full_throttle: Curve = quantity("rpm, N m")
    zero_throttle: Curve = quantity("rpm, N m")
    # a restricted FSAE GSX-R600 13500 rpm, a 2005 F1 V10 ~19000, road cars 6000-9000
    rev_limit: float = quantity("rpm", ge=1000.0, le=ENGINE_RPM_MAX)
    idle_speed: float = quantity("rpm", ge=100.0, le=ENGINE_RPM_MAX, doc="below rev_limit")
    # FSAE 9.6e-3 (table 4.3), a road car's engine and flywheel ~0.1-0.3
    inertia: float = quantity("kg m^2", ge=1.0e-4, le=10.0)

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on a bad torque curve or an idle speed at or above the rev limit.

        Each curve needs 2 to 32 points with strictly increasing engine speed.

        Args:
            file: Vehicle file named in the error.
            path: Dotted path of this section in the file.
        """
        for name in ("full_throttle", "zero_throttle"):
            curve = getattr(self, name)
            if len(curve) < 2:
                raise ConfigError(file, f"{path}.{name}", "needs at least two [rpm, torque] points")
            if len(curve) > 32:
                raise ConfigError(file, f"{path}.{name}", "at most 32 points")
            rpms = [p[0] for p in curve]
            if any(b <= a for a, b in zip(rpms, rpms[1:])):
                raise ConfigError(file, f"{path}.{name}", "engine speeds must increase strictly")
            for i, (rpm, torque) in enumerate(curve):
                if not 0.0 <= rpm <= ENGINE_RPM_MAX:
                    raise ConfigError(file, f"{path}.{name}[{i}]", f"engine speed must be within 0..{ENGINE_RPM_MAX:g} rpm, "
                                                                   f"got {rpm:g}")
                if not abs(torque) <= ENGINE_TORQUE_MAX:
                    raise ConfigError(file, f"{path}.{name}[{i}]", f"torque must be within +-{ENGINE_TORQUE_MAX:g} N m, "
                                                                   f"got {torque:g}")
        if self.idle_speed >= self.rev_limit:
            raise ConfigError(file, f"{path}.idle_speed", "must be below rev_limit")


@dataclass(frozen=True)
class Clutch:
    """Drive clutch: torque capacity [N m] and inertias either side [kg m^2]."""

    max_torque: float = quantity("N m", gt=0.0, le=1.0e4, doc="FSAE 130 N m, a road car's ~300-800")
    inertia_in: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)
    inertia_out: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)


@dataclass(frozen=True)
class Gearbox:
    """Gearbox: forward ratios [-], inertias either side [kg m^2] and shift time [s]."""

    # equivalent ratios (with the primary drive): FSAE 5.36..2.09 (table 4.2); an overdrive
    # ~0.6, a truck's crawler ~15
    ratios: tuple[float, ...] = quantity("-", ge=0.1, le=50.0)
    inertia_in: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)
    inertia_out: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)
    shift_time: float = quantity("s", ge=0.0, le=1.0)

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless there are 1 to 8 forward gears.

        Args:
            file: Vehicle file named in the error.
            path: Dotted path of this section in the file.
        """
        if not 1 <= len(self.ratios) <= 8:
            raise ConfigError(file, f"{path}.ratios", "needs 1 to 8 forward gears")


@dataclass(frozen=True)
class FinalDrive:
    """Final drives: front and rear ratios [-] and inertias either side [kg m^2]."""

    ratio_front: float = quantity("-", ge=0.5, le=20.0, doc="FSAE 3.76, a road car 3-4.5")
    ratio_rear: float = quantity("-", ge=0.5, le=20.0, doc="as ratio_front")
    inertia_in: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)
    inertia_out: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)


@dataclass(frozen=True)
class Differentials:
    """Axle limited-slip differentials: torque bias ratios [-] (1 = open)."""

    # cam-and-pawl ~2.5, Torsen 3-5; 20 is as good as locked
    bias_ratio_front: float = quantity("-", ge=1.0, le=20.0)
    bias_ratio_rear: float = quantity("-", ge=1.0, le=20.0)


@dataclass(frozen=True)
class Brakes:
    """Brakes: pedal force [N] and ratio, front bias [-], master cylinder [m^2], torque [N m/MPa]."""

    pedal_force_max: float = quantity("N", ge=50.0, le=3000.0, doc="FSAE 500 N (4.2.8); a panic stop ~1500")
    pedal_ratio: float = quantity("-", ge=1.0, le=20.0, doc="usual 4-7")
    front_bias: float = quantity("-", ge=0.0, le=1.0)
    # a 1/2 in bore is 1.27e-4 m^2, 3/4 in 2.85e-4, 2 in 2.0e-3
    master_cylinder_area: float = quantity("m^2", ge=1.0e-5, le=1.0e-2)
    # FSAE 120 N m/MPa, a road car's front ~300-600
    torque_per_pressure_front: float = quantity("N m/MPa", ge=0.0, le=1.0e4)
    torque_per_pressure_rear: float = quantity("N m/MPa", ge=0.0, le=1.0e4)


@dataclass(frozen=True)
class Steering:
    """Steering: rack ratios [rad/m], steering-wheel travel [deg], Ackermann fraction [-], and what the
    driver feels through it: the steering axis's geometry, friction and damping (force feedback only)."""

    # FSAE 92.6 and 19.07 rad/m (4.2.7); a road car's rack ~50 mm/rev (126 rad/m) and ~8 rad/m
    rack_ratio: float = quantity("rad/m", ge=1.0, le=1000.0, doc="steering-wheel angle per rack travel")
    rack_to_wheel: float = quantity("rad/m", ge=1.0, le=1000.0, doc="road-wheel angle per rack travel")
    max_angle: float = quantity("deg", gt=0.0, le=1080.0,
                                doc="steering-wheel travel each way: FSAE 100 deg, a road car ~540")
    ackermann: float = quantity("-", ge=0.0, le=1.0, default=0.0)
    # The geometry and the friction below are felt, not driven: only force feedback reads them
    # (dil_app/vehicle/steering_feel.py); the model (pack.py) does not, so they never change
    # the car's motion. The thesis (4.2.7) gives none: 0 (an old file) = not felt.
    # FSAE cars: 3-7 deg caster, 4-8 deg kingpin inclination; a road car 3-10 / 10-15 deg
    caster_angle: float = quantity("deg", ge=-10.0, le=20.0, default=0.0,
                                   doc="steering axis tilted back (top rearward), side view")
    kingpin_inclination: float = quantity("deg", ge=-5.0, le=25.0, default=0.0,
                                          doc="steering axis tilted in (top inboard), front view")
    # FSAE 10-25 mm trail and 0-40 mm scrub; a road car's trail ~20-40 mm, scrub -20..+20 mm
    mechanical_trail: float = quantity("m", ge=-0.1, le=0.2, default=0.0,
                                       doc="ground point of the steering axis ahead of the contact patch")
    scrub_radius: float = quantity("m", ge=-0.1, le=0.2, default=0.0,
                                   doc="contact patch outboard of the steering axis's ground point")
    # at the steering wheel: rack, column joints and seals; a manual FSAE rack ~0.2-1 N m, a road car's EPS ~1-3
    friction_torque: float = quantity("N m", ge=0.0, le=20.0, default=0.0,
                                      doc="Coulomb friction of the steering system at the steering wheel")
    damping: float = quantity("N m s/rad", ge=0.0, le=5.0, default=0.0,
                              doc="viscous damping of the steering system on steering-wheel speed")

    @property
    def overall_ratio(self) -> float:
        """Steering-wheel angle per road-wheel angle [-]."""
        return self.rack_ratio / self.rack_to_wheel


@dataclass(frozen=True)
class Aero:
    """Aerodynamics: drag and lift areas [m^2], air density [kg/m^3], centre of pressure in Fr1 [m]."""

    drag_area: float = quantity("m^2", ge=0.0, le=10.0, default=0.0, doc="Cd*A: a winged FSAE car ~1.5, a truck ~6")
    lift_area: float = quantity("m^2", ge=-10.0, le=10.0, default=0.0,
                                doc="Cl*A, positive = downforce: FSAE wings ~3-4, an F1 car ~5")
    # ISA sea level 1.225; 4000 m altitude 0.82, -30 C 1.45
    air_density: float = quantity("kg/m^3", ge=0.5, le=2.0, default=1.2)
    center_of_pressure: Vec3 = quantity("m", ge=-10.0, le=10.0, default=(1.3, 0.0, 0.3))


# --- centre coupling models: looked up by `type` -----------------------------------

PRESSURE_LAWS = {"square": 2, "linear": 1}  # eq. 3.1's exponent of the speed difference, by reading

@dataclass(frozen=True)
class HaldexCoupling:
    """Haldex limited-slip coupling (thesis 3.4); see ``vehicle.coupling`` for the equations."""

    code: ClassVar[int] = 1
    # Haldex's 7.89e5 (3.4); a factor of 1000 either way covers any reading of eq. 3.1
    Kc: float = quantity("MBengt rpm^2/MPa", ge=1.0e2, le=1.0e9, doc="[MBengt rpm/MPa] with pressure_law linear")
    clutch_faces: int = quantity("-", gt=0, le=40, doc="8 (3.4); a plate pack has at most a few dozen")
    friction: float = quantity("-", ge=0.01, le=1.0, doc="wet plates in oil 0.10-0.14, dry ~0.3-0.5")
    effective_radius: float = quantity("m", ge=0.005, le=0.5, doc="~55 mm (a 130 mm plate pack)")
    piston_area: float = quantity("m^2", ge=1.0e-5, le=0.1, doc="~2.5e-3 (a 56 mm piston)")
    torque_cap: float = quantity("N m", gt=0.0, le=1.0e4, doc="300 N m (3.4); a road car's Haldex ~1500-3000")
    max_stiffness: float = quantity("MBengt", gt=0.0, le=1.0e5, doc="5000 (3.7)")
    # 0.06 s estimated; below 0.1 ms it is no lag at the 1 ms step
    hydraulic_lag: float = quantity("s", ge=1.0e-4, le=10.0)
    inertia_in: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)
    inertia_out: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)
    # reading of eq. 3.1: Pc = Cc dn^2 / Kc (square) or Pc = Cc dn / Kc (linear: torque / speed
    # difference = stiffness, as 3.4 defines the word); see vehicle.coupling
    pressure_law: str = quantity("", default="square", doc="eq. 3.1 reading: square | linear")
    type: str = "haldex"

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless ``pressure_law`` is one of :data:`PRESSURE_LAWS`.

        Args:
            file: Vehicle file named in the error.
            path: Dotted path of this section in the file.
        """
        if self.pressure_law not in PRESSURE_LAWS:
            p = f"{path}." if path else ""
            raise ConfigError(file, f"{p}pressure_law", f"must be one of {', '.join(PRESSURE_LAWS)}, "
                                                        f"got {self.pressure_law!r}")


@dataclass(frozen=True)
class ViscousCoupling:
    """Passive viscous coupling (thesis 3.8.1): torque from a curve over speed difference."""

    code: ClassVar[int] = 2
    # points [rad/s, N m]: speed differences 0..1000 rad/s, torques within +-1e4 N m (validate)
    curve: Curve = quantity("rad/s, N m")
    drag: float = quantity("N m s/rad", ge=0.0, le=1.0e4, doc="slope of the curve beyond its last point")
    inertia_in: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)
    inertia_out: float = quantity("kg m^2", ge=0.0, le=DRIVELINE_INERTIA_MAX)
    type: str = "viscous"

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on a bad torque curve.

        The curve needs 2 to 8 points, starting at (0 rad/s, 0 N m), with increasing speed difference.

        Args:
            file: Vehicle file named in the error.
            path: Dotted path of this section in the file.
        """
        xs = [p[0] for p in self.curve]
        if len(xs) < 2 or xs[0] != 0.0 or any(b <= a for a, b in zip(xs, xs[1:])):
            raise ConfigError(file, f"{path}.curve", "needs points starting at 0 rad/s with increasing speed difference")
        if self.curve[0][1] != 0.0:
            raise ConfigError(file, f"{path}.curve", "torque at zero speed difference must be 0")
        if len(xs) > 8:
            raise ConfigError(file, f"{path}.curve", "at most 8 points")
        for i, (dn, torque) in enumerate(self.curve):
            if dn > 1000.0 or abs(torque) > 1.0e4:
                raise ConfigError(file, f"{path}.curve[{i}]", "must be within 0..1000 rad/s and +-1e4 N m, "
                                                              f"got [{dn:g}, {torque:g}]")


@dataclass(frozen=True)
class NoCoupling:
    """Rear-wheel drive (thesis 3.8.2): no drive to the front axle."""

    code: ClassVar[int] = 0
    type: str = "none"


COUPLINGS: dict[str, type] = {"haldex": HaldexCoupling, "viscous": ViscousCoupling, "none": NoCoupling}


class Coupling:
    """Tagged union of the coupling models, chosen by the ``type`` field."""

    @staticmethod
    def from_config(data: Any, file: str, path: str) -> Any:
        """Build the coupling class named by ``data["type"]`` (one of :data:`COUPLINGS`).

        Args:
            data: The ``coupling`` mapping from the vehicle file.
            file: Vehicle file named in errors.
            path: Dotted path of this section in the file.

        Returns:
            A :class:`HaldexCoupling`, :class:`ViscousCoupling` or :class:`NoCoupling`.

        Raises:
            ConfigError: ``type`` is missing or unknown, or a field is invalid.
        """
        if not isinstance(data, dict) or "type" not in data:
            raise ConfigError(file, f"{path}.type", f"missing; one of {', '.join(COUPLINGS)}")
        kind = data["type"]
        cls = COUPLINGS.get(kind) if isinstance(kind, str) else None
        if cls is None:
            raise ConfigError(file, f"{path}.type", f"unknown coupling type {kind!r}; one of {', '.join(COUPLINGS)}")
        return build(cls, data, file, path)


@dataclass(frozen=True)
class Numerics:
    """Integration: time step ``dt`` [s], ``substeps`` per step, tire low-speed threshold [m/s]."""

    # 1 kHz shipped; below 10 us (100 kHz) a second of driving is 10^5 steps for no accuracy
    dt: float = quantity("s", ge=1.0e-5, le=0.005, default=0.001)
    substeps: int = quantity("-", ge=1, le=20, default=1)
    low_speed: float = quantity("m/s", gt=0.0, le=10.0, default=1.0, doc="below this, tire low-speed damping fades in")


@dataclass(frozen=True)
class VehicleParams:
    """All parameters of one vehicle file (thesis chapter 4), one section per subsystem."""

    name: str
    body: MassBody
    driver: MassBody
    geometry: Geometry
    front_corner: Corner
    rear_corner: Corner
    suspension: Suspension
    tires: Tires
    engine: Engine
    clutch: Clutch
    gearbox: Gearbox
    final_drive: FinalDrive
    differentials: Differentials
    coupling: Coupling  # one of COUPLINGS
    brakes: Brakes
    steering: Steering
    aero: Aero = field(default_factory=Aero)
    numerics: Numerics = field(default_factory=Numerics)
    mass_removed: MassBody | None = None
    description: str = ""

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless body mass is positive and exceeds ``mass_removed``.

        Args:
            file: Vehicle file named in the error.
            path: Dotted path of this section (unused: errors name top-level fields).
        """
        if self.body.mass < BODY_MASS_MIN:
            raise ConfigError(file, "body.mass", f"must be >= {BODY_MASS_MIN:g} kg, got {self.body.mass:g} "
                                                 "(an FSAE car's sprung mass is ~200 kg)")
        for i, axis in enumerate("xyz"):
            if self.body.inertia[i] < BODY_INERTIA_MIN:
                raise ConfigError(file, f"body.inertia[{i}]",
                                  f"I{axis}{axis} must be >= {BODY_INERTIA_MIN:g} kg m^2, got {self.body.inertia[i]:g} "
                                  "(an FSAE body's smallest, roll, is 29.3; table 4.5)")
        if self.mass_removed is not None and self.mass_removed.mass >= self.body.mass:
            raise ConfigError(file, "mass_removed.mass", "must be less than body.mass")


@dataclass(frozen=True)
class Vehicle:
    """A loaded vehicle: typed parameters, its tire, where they came from and their hash."""

    params: VehicleParams
    tire: TireParams
    path: str
    sha256: str  # over the vehicle file, its bases and the .tir, in load order
