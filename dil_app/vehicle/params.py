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


@dataclass(frozen=True)
class MassBody:
    """A rigid mass: ``mass`` [kg], ``cg`` in Fr1 [m], principal ``inertia`` about its CG [kg m^2]."""

    mass: float = quantity("kg", ge=0.0)
    cg: Vec3 = quantity("m")
    inertia: Vec3 = quantity("kg m^2", ge=0.0, default=(0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Geometry:
    """Wheelbase, front and rear track [m] and rear-axle position in Fr1 [m]."""

    wheelbase: float = quantity("m", gt=0.0)
    track_front: float = quantity("m", gt=0.0)
    track_rear: float = quantity("m", gt=0.0)
    rear_axle_x: float = quantity("m", doc="rear axle position in Fr1")


@dataclass(frozen=True)
class Corner:
    """Unsprung mass of one corner: the wheel (rim, tire, hub, brake) and the carrier."""

    wheel_mass: float = quantity("kg", gt=0.0)
    wheel_inertia: Vec3 = quantity("kg m^2", ge=0.0, doc="Ixx, Iyy, Izz of the wheel (Izz adds to the car's yaw inertia)")
    spin_inertia: float = quantity("kg m^2", gt=0.0, doc="everything turning with the wheel: rim, tire, hub, rotor, CV joint")
    carrier_mass: float = quantity("kg", ge=0.0)
    carrier_inertia: Vec3 = quantity("kg m^2", ge=0.0)


@dataclass(frozen=True)
class AxleSuspension:
    """Suspension of one axle: rates [N/m], damping [N s/m], static alignment [deg], travel [m]."""

    wheel_rate: float = quantity("N/m", gt=0.0)
    damper_bump: float = quantity("N s/m", ge=0.0)
    damper_rebound: float = quantity("N s/m", ge=0.0)
    static_camber: float = quantity("deg", ge=-10.0, le=10.0, doc="negative = top of the wheel leans inward")
    static_toe: float = quantity("deg", ge=-5.0, le=5.0, doc="positive = toe-in")
    bump_travel: float = quantity("m", gt=0.0)
    rebound_travel: float = quantity("m", gt=0.0)
    bump_stop_rate: float = quantity("N/m", gt=0.0)


@dataclass(frozen=True)
class Suspension:
    """Front and rear axle suspensions."""

    front: AxleSuspension
    rear: AxleSuspension


@dataclass(frozen=True)
class TireScaling:
    """Overrides of the .tir scaling factors (None keeps the file's value)."""

    LMUX: float | None = quantity("-", ge=0.0, default=None)
    LMUY: float | None = quantity("-", ge=0.0, default=None)
    LKX: float | None = quantity("-", ge=0.0, default=None)
    LKY: float | None = quantity("-", ge=0.0, default=None)
    LFZO: float | None = quantity("-", gt=0.0, default=None)
    LTR: float | None = quantity("-", ge=0.0, default=None)
    LRES: float | None = quantity("-", ge=0.0, default=None)

    def overrides(self) -> dict[str, float]:
        """Return the scaling factors that are set, by .tir name (e.g. ``{"LMUX": 0.9}``)."""
        return {k: v for k, v in self.__dict__.items() if v is not None}


@dataclass(frozen=True)
class Tires:
    """Tires: the .tir file, its scaling overrides and vertical damping [N s/m]."""

    file: str = quantity("", doc=".tir property file, relative to the vehicle file")
    scaling: TireScaling = field(default_factory=TireScaling)
    vertical_damping: float = quantity("N s/m", ge=0.0, default=50.0)


@dataclass(frozen=True)
class Engine:
    """Engine: torque curves [rpm, N m] at full and zero throttle, speeds [rpm], inertia [kg m^2]."""

    full_throttle: Curve = quantity("rpm, N m")
    zero_throttle: Curve = quantity("rpm, N m")
    rev_limit: float = quantity("rpm", gt=0.0)
    idle_speed: float = quantity("rpm", gt=0.0)
    inertia: float = quantity("kg m^2", gt=0.0)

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
        if self.idle_speed >= self.rev_limit:
            raise ConfigError(file, f"{path}.idle_speed", "must be below rev_limit")


@dataclass(frozen=True)
class Clutch:
    """Drive clutch: torque capacity [N m] and inertias either side [kg m^2]."""

    max_torque: float = quantity("N m", gt=0.0)
    inertia_in: float = quantity("kg m^2", ge=0.0)
    inertia_out: float = quantity("kg m^2", ge=0.0)


@dataclass(frozen=True)
class Gearbox:
    """Gearbox: forward ratios [-], inertias either side [kg m^2] and shift time [s]."""

    ratios: tuple[float, ...] = quantity("-", gt=0.0)
    inertia_in: float = quantity("kg m^2", ge=0.0)
    inertia_out: float = quantity("kg m^2", ge=0.0)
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

    ratio_front: float = quantity("-", gt=0.0)
    ratio_rear: float = quantity("-", gt=0.0)
    inertia_in: float = quantity("kg m^2", ge=0.0)
    inertia_out: float = quantity("kg m^2", ge=0.0)


@dataclass(frozen=True)
class Differentials:
    """Axle limited-slip differentials: torque bias ratios [-] (1 = open)."""

    bias_ratio_front: float = quantity("-", ge=1.0)
    bias_ratio_rear: float = quantity("-", ge=1.0)


@dataclass(frozen=True)
class Brakes:
    """Brakes: pedal force [N] and ratio, front bias [-], master cylinder [m^2], torque [N m/MPa]."""

    pedal_force_max: float = quantity("N", gt=0.0)
    pedal_ratio: float = quantity("-", gt=0.0)
    front_bias: float = quantity("-", ge=0.0, le=1.0)
    master_cylinder_area: float = quantity("m^2", gt=0.0)
    torque_per_pressure_front: float = quantity("N m/MPa", ge=0.0)
    torque_per_pressure_rear: float = quantity("N m/MPa", ge=0.0)


@dataclass(frozen=True)
class Steering:
    """Steering: rack ratios [rad/m], steering-wheel travel [deg] and Ackermann fraction [-]."""

    rack_ratio: float = quantity("rad/m", gt=0.0, doc="steering-wheel angle per rack travel")
    rack_to_wheel: float = quantity("rad/m", gt=0.0, doc="road-wheel angle per rack travel")
    max_angle: float = quantity("deg", gt=0.0, doc="steering-wheel travel each way")
    ackermann: float = quantity("-", ge=0.0, le=1.0, default=0.0)

    @property
    def overall_ratio(self) -> float:
        """Steering-wheel angle per road-wheel angle [-]."""
        return self.rack_ratio / self.rack_to_wheel


@dataclass(frozen=True)
class Aero:
    """Aerodynamics: drag and lift areas [m^2], air density [kg/m^3], centre of pressure in Fr1 [m]."""

    drag_area: float = quantity("m^2", ge=0.0, default=0.0, doc="Cd*A")
    lift_area: float = quantity("m^2", default=0.0, doc="Cl*A, positive = downforce")
    air_density: float = quantity("kg/m^3", gt=0.0, default=1.2)
    center_of_pressure: Vec3 = quantity("m", default=(1.3, 0.0, 0.3))


# --- centre coupling models: looked up by `type` -----------------------------------

PRESSURE_LAWS = {"square": 2, "linear": 1}  # eq. 3.1's exponent of the speed difference, by reading

@dataclass(frozen=True)
class HaldexCoupling:
    """Haldex limited-slip coupling (thesis 3.4); see ``vehicle.coupling`` for the equations."""

    code: ClassVar[int] = 1
    Kc: float = quantity("MBengt rpm^2/MPa", gt=0.0, doc="[MBengt rpm/MPa] with pressure_law linear")
    clutch_faces: int = quantity("-", gt=0)
    friction: float = quantity("-", gt=0.0)
    effective_radius: float = quantity("m", gt=0.0)
    piston_area: float = quantity("m^2", gt=0.0)
    torque_cap: float = quantity("N m", gt=0.0)
    max_stiffness: float = quantity("MBengt", gt=0.0)
    hydraulic_lag: float = quantity("s", gt=0.0)
    inertia_in: float = quantity("kg m^2", ge=0.0)
    inertia_out: float = quantity("kg m^2", ge=0.0)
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
    curve: Curve = quantity("rad/s, N m")
    drag: float = quantity("N m s/rad", ge=0.0, doc="slope of the curve beyond its last point")
    inertia_in: float = quantity("kg m^2", ge=0.0)
    inertia_out: float = quantity("kg m^2", ge=0.0)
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

    dt: float = quantity("s", gt=0.0, le=0.005, default=0.001)
    substeps: int = quantity("-", ge=1, le=20, default=1)
    low_speed: float = quantity("m/s", gt=0.0, default=1.0, doc="below this, tire low-speed damping fades in")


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
        if self.body.mass <= 0.0:
            raise ConfigError(file, "body.mass", f"must be > 0 kg, got {self.body.mass}")
        if self.mass_removed is not None and self.mass_removed.mass >= self.body.mass:
            raise ConfigError(file, "mass_removed.mass", "must be less than body.mass")


@dataclass(frozen=True)
class Vehicle:
    """A loaded vehicle: typed parameters, its tire, where they came from and their hash."""

    params: VehicleParams
    tire: TireParams
    path: str
    sha256: str  # over the vehicle file, its bases and the .tir, in load order
