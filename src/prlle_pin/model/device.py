"""The exoskeleton: D–H tables (Table 2), links, joints, actuators, braces and sizing (Table 3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import DeviceFitError, ParameterError
from ..naming import ACTUATED_JOINTS, BRACE_NAMES, JOINTS, SIDES
from ..tables import read_table
from .actuators import ActuatorSpec
from .anthropometry import Subject
from .inertia import LinkInertia, solid_cylinder

TOTAL_MASS_KG = 16.66


@dataclass(frozen=True)
class DHRow:
    """One row of a standard D–H table: T = Rz(θ + offset) Tz(d) Tx(a) Rx(α).

    Attributes:
        theta_offset: Constant added to the joint angle [rad].
        d: Offset along the previous z axis [m].
        a: Link length along the new x axis [m].
        alpha: Twist about the new x axis [rad].
    """

    theta_offset: float
    d: float
    a: float
    alpha: float

    def transform(self, theta: float) -> np.ndarray:
        """The 4×4 homogeneous transform T_{i-1}^{i} at joint angle ``theta`` [rad]."""
        ct, st = np.cos(theta + self.theta_offset), np.sin(theta + self.theta_offset)
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        return np.array(
            [
                [ct, -st * ca, st * sa, self.a * ct],
                [st, ct * ca, -ct * sa, self.a * st],
                [0.0, sa, ca, self.d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )


def dh_table(side: str, lengths: tuple[float, ...]) -> tuple[DHRow, ...]:
    """Table 2 for one leg with the given link lengths a₁…a₅ [m]."""
    if side not in SIDES:
        raise ParameterError("side", side, f"one of {', '.join(SIDES)}")
    rows = [r for r in read_table("dh_table2.csv") if r["side"] == side]
    return tuple(
        DHRow(
            float(r["theta_offset_pi"]) * np.pi,
            float(r["d_m"]),
            float(a),
            float(r["alpha_pi"]) * np.pi,
        )
        for r, a in zip(rows, lengths, strict=True)
    )


@dataclass(frozen=True)
class Range:
    """A closed interval with a unit, for fit checks."""

    low: float
    high: float
    unit: str = "m"

    def check(self, quantity: str, value: float) -> None:
        """Raise `DeviceFitError` if ``value`` lies outside the interval."""
        if not self.low <= value <= self.high:
            raise DeviceFitError(quantity, value, self.low, self.high, self.unit)


#: Kinds of link description: the published hip housing, two shapes, or an explicit tensor.
SHAPES = ("plle-sim", "cylinder", "box", "tensor")


@dataclass(frozen=True)
class LinkShape:
    """How a link's inertia follows from its mass and length.

    Attributes:
        kind: ``"plle-sim"`` (links 1–2 only: mass, CoM and tensor of the published hip
            housing), ``"cylinder"`` (solid, along the link), ``"box"`` (a plate: length
            along x, ``thickness`` along y, ``width`` along z) or ``"tensor"`` (given).
        radius: Cylinder radius [m].
        width: Box width [m].
        thickness: Box thickness [m].
        com_fraction: CoM along the link from its proximal joint, as a fraction of its length
            [-] (so it follows the length when the device is adjusted).
        com_offset: CoM off the link's line, (y, z) in D–H frame i [m].
        inertia: For ``"tensor"``: (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the CoM in D–H frame i
            [kg·m²] (it does not change with the length).
    """

    kind: str
    radius: float | None = None
    width: float | None = None
    thickness: float | None = None
    com_fraction: float = 0.5
    com_offset: tuple[float, float] = (0.0, 0.0)
    inertia: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.kind not in SHAPES:
            raise ParameterError("shape", self.kind, f"one of {', '.join(SHAPES)}")

    @property
    def off_axis(self) -> bool:
        """Whether the description has anything off the joint line (the left leg mirrors it)."""
        return self.kind == "tensor" or any(self.com_offset)

    def link(self, mass: float, a: float) -> LinkInertia:
        """The link's mass properties in D–H frame i for mass [kg] and length ``a`` [m]."""
        com = np.array([-a * (1.0 - self.com_fraction), *self.com_offset])
        if self.kind == "cylinder":
            tensor = solid_cylinder(mass, a, self.radius, axis=0)
        elif self.kind == "box":
            w, t = self.width, self.thickness
            tensor = np.diag(
                [
                    mass * (t**2 + w**2) / 12,
                    mass * (a**2 + w**2) / 12,
                    mass * (a**2 + t**2) / 12,
                ]
            )
        elif self.kind == "tensor":
            ixx, iyy, izz, ixy, ixz, iyz = self.inertia
            return LinkInertia.from_entries(mass, com, ixx, iyy, izz, ixy=ixy, ixz=ixz, iyz=iyz)
        else:
            raise ParameterError("shape", self.kind, "given hip links for plle-sim")
        return LinkInertia(mass, com, tensor)


@dataclass(frozen=True)
class JointSpec:
    """One joint of the device: actuated (with its drive) or passive (spring and damper).

    Attributes:
        actuated: Whether a motor drives it.
        actuator: The drive of an actuated joint.
        stiffness: Spring of a passive joint, holding it at 0 [N·m/rad].
        damping: Damper of a passive joint [N·m·s/rad].
    """

    actuated: bool
    actuator: ActuatorSpec | None = None
    stiffness: float = 0.0
    damping: float = 0.0

    def __post_init__(self) -> None:
        if self.actuated and self.actuator is None:
            raise ParameterError("actuator", None, "an ActuatorSpec for an actuated joint")
        for name in ("stiffness", "damping"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "a non-negative number")


@dataclass(frozen=True)
class BraceSpec:
    """Where the braces sit and, for compliant braces, how stiff they are (all braces alike).

    Attributes:
        positions: Per brace (thigh, shank, foot): its place along the segment from the
            proximal joint as a fraction of the segment's length [-], or None (at the child's
            segment CoM, the default).
        translational_stiffness: [N/m].
        rotational_stiffness: [N·m/rad].
        translational_damping: [N·s/m].
        rotational_damping: [N·m·s/rad].
    """

    positions: tuple[float | None, float | None, float | None] = (None, None, None)
    translational_stiffness: float = 5.0e3
    rotational_stiffness: float = 50.0
    translational_damping: float = 50.0
    rotational_damping: float = 0.5

    def position(self, brace: str) -> float | None:
        """The fraction along the segment of one brace, or None (child's CoM)."""
        return self.positions[BRACE_NAMES.index(brace)]


def paper_actuator() -> ActuatorSpec:
    """The drive of each actuated joint of the paper's model.

    The paper models a brushless motor behind a 100:1 harmonic drive with a 10 ms torque loop,
    no rotor inertia and no limits (`sim.actuator` defaults). It names no motor, so the
    electrical figures (k_t, R, η; used only by the sizing metrics, never by the dynamics) are
    those of the example drive ``example_maxon.toml`` (maxon EC 90 flat, 24 V winding).
    """
    return ActuatorSpec(
        gear_ratio=100.0,
        rotor_inertia=0.0,
        torque_constant=0.0705,
        winding_resistance=0.422,
        efficiency=0.8,
        continuous_torque=math.inf,
        peak_torque=math.inf,
        max_speed=math.inf,
        time_constant=0.01,
    )


def paper_joints() -> tuple[JointSpec, ...]:
    """Four actuated joints per leg and the passive hip transverse joint (100 N·m/rad, 0.5)."""
    return tuple(
        JointSpec(True, paper_actuator())
        if joint in ACTUATED_JOINTS
        else JointSpec(False, None, 100.0, 0.5)
        for joint in JOINTS
    )


def paper_shapes() -> tuple[LinkShape, ...]:
    """Table 3's shapes (``device_table3.csv``): hip housings from PLLE-Sim, tubes, a plate."""
    shapes = []
    for row in read_table("device_table3.csv"):
        if row["shape"] == "cylinder":
            shapes.append(LinkShape("cylinder", radius=float(row["radius_mm"]) / 1000))
        elif row["shape"] == "box":
            shapes.append(
                LinkShape(
                    "box",
                    width=float(row["width_mm"]) / 1000,
                    thickness=float(row["thickness_mm"]) / 1000,
                )
            )
        else:
            shapes.append(LinkShape(row["shape"]))
    return tuple(shapes)


@dataclass(frozen=True)
class Device:
    """The exoskeleton per leg, at one size setting: links, joints, actuators, braces, range.

    The description is the right leg's; the left leg mirrors it through each D–H xz-plane
    (y → −y) unless ``left`` describes it on its own.

    Attributes:
        lengths: Link lengths a₁…a₅ [m] (a₃ thigh link, a₄ shank link, adjustable).
        masses: Link masses [kg] (Table 3; for ``plle-sim`` hip links the published link's
            mass is simulated, this one only counted in `total_mass`).
        thigh_range: Adjustment range of the thigh link [m].
        shank_range: Adjustment range of the shank link, knee to sole [m].
        height_range: User heights the device is designed for [m].
        leg_length_range: User leg lengths the device is designed for [m].
        name: The device's name.
        shapes: Per link, how its inertia follows (default: Table 3's shapes).
        joints: Per joint in `JOINTS` order (default: the paper's four motors per leg and the
            passive hip transverse joint).
        braces: Brace positions and compliance.
        left: The left leg's own description (masses, shapes, joints, lengths a₁, a₂, a₅), or
            None to mirror this one.
        source_sha256: SHA-256 of the device file's content, for files.
    """

    lengths: tuple[float, float, float, float, float]
    masses: tuple[float, float, float, float, float]
    thigh_range: Range = Range(0.290, 0.420)
    shank_range: Range = Range(0.360, 0.490)
    height_range: Range = Range(1.15, 1.48)
    leg_length_range: Range = Range(0.65, 0.91)
    name: str = "paper"
    shapes: tuple[LinkShape, ...] = field(default_factory=paper_shapes)
    joints: tuple[JointSpec, ...] = field(default_factory=paper_joints)
    braces: BraceSpec = BraceSpec()
    left: Device | None = None
    source_sha256: str | None = None

    def __post_init__(self) -> None:
        for name, values in (("lengths", self.lengths), ("masses", self.masses)):
            if len(values) != 5 or not all(math.isfinite(x) and x >= 0.0 for x in values):
                raise ParameterError(name, values, "five non-negative numbers [m or kg]")
        for name, values in (("shapes", self.shapes), ("joints", self.joints)):
            if len(values) != 5:
                raise ParameterError(name, values, "one per link/joint (five)")

    @classmethod
    def paper(cls) -> Device:
        """The device of Table 3 at its nominal setting (the 10-year-old boy)."""
        rows = read_table("device_table3.csv")
        return cls(
            tuple(float(r["length_mm"]) / 1000 for r in rows),
            tuple(float(r["mass_kg"]) for r in rows),
        )

    @classmethod
    def from_file(cls, path) -> Device:
        """Read a device file (TOML); see `device_file` for the format.

        Raises:
            DeviceFileError: Syntax error (with line and column) or a bad key or value.
        """
        from .device_file import read_device

        return read_device(path)

    def to_toml(self) -> str:
        """This device as a commented device file that reads back to an equal device."""
        from .device_file import device_toml

        return device_toml(self)

    @property
    def total_mass(self) -> float:
        """Both legs [kg]."""
        return sum(self.masses) + sum(self.leg("left").masses)

    def leg(self, side: str) -> Device:
        """The description of one leg (the left one is ``left``, or this one mirrored)."""
        if side not in SIDES:
            raise ParameterError("side", side, f"one of {', '.join(SIDES)}")
        return self.left if side == "left" and self.left is not None else self

    def joint(self, name: str, side: str = "right") -> JointSpec:
        """One joint's description."""
        return self.leg(side).joints[JOINTS.index(name)]

    def actuated(self, side: str = "right") -> tuple[str, ...]:
        """The actuated joints of a leg, in `JOINTS` order."""
        return tuple(
            j for j, spec in zip(JOINTS, self.leg(side).joints, strict=True) if spec.actuated
        )

    def actuators(self) -> dict[str, dict[str, ActuatorSpec]]:
        """Per side, each actuated joint's drive: side → joint → `ActuatorSpec`."""
        return {
            side: {
                j: spec.actuator
                for j, spec in zip(JOINTS, self.leg(side).joints, strict=True)
                if spec.actuated
            }
            for side in SIDES
        }

    def fit(self, subject: Subject) -> Device:
        """Set the thigh and shank links (of both legs) for ``subject``.

        Raises:
            DeviceFitError: The child's height, leg length, upper or lower leg length lies
                outside the device's range; the message names the quantity and both values.
        """
        self.height_range.check("height", subject.height)
        self.leg_length_range.check("leg_length", subject.leg_length)
        self.thigh_range.check("upper_leg_length", subject.upper_leg_length)
        self.shank_range.check("lower_leg_length", subject.lower_leg_length)

        def adjusted(device: Device) -> tuple[float, ...]:
            lengths = list(device.lengths)
            lengths[2] = subject.upper_leg_length
            lengths[3] = subject.shank_length
            return tuple(lengths)

        left = None if self.left is None else replace(self.left, lengths=adjusted(self.left))
        return replace(self, lengths=adjusted(self), left=left)

    def link_inertias(
        self, hip_links: tuple[LinkInertia, LinkInertia], side: str = "right"
    ) -> list[LinkInertia]:
        """One leg's own mass properties per link, in D–H frame i [kg, m, kg·m²].

        Links described as ``plle-sim`` (the hip housings 1–2, where the child has no mass)
        are ``hip_links``, from the published model; the others follow from their shape
        (`LinkShape`; Table 3's: a solid cylinder along the link for thigh and shank, a plate
        for the foot, each with its centre of mass at the link's midpoint on the joint line).
        The left leg mirrors the right one's off-axis descriptions unless given on its own.
        """
        leg = self.leg(side)
        mirror = side == "left" and self.left is None
        links = []
        for i, (shape, a, m) in enumerate(zip(leg.shapes, leg.lengths, leg.masses, strict=True)):
            if shape.kind == "plle-sim":
                if i > 1:
                    raise ParameterError("shape", shape.kind, "plle-sim only for links 1-2")
                links.append(hip_links[i])
                continue
            link = shape.link(m, a)
            links.append(link.reflected_y() if mirror and shape.off_axis else link)
        return links

    def describe(self) -> dict:
        """The values of this device as plain data (for ``metadata.json`` and ``device check``)."""
        from .device_file import device_values

        return device_values(self)
