"""The paper's exoskeleton: D–H tables (Table 2), link lengths and masses (Table 3), sizing."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import DeviceFitError, ParameterError
from ..naming import SIDES
from ..tables import read_table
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


@dataclass(frozen=True)
class Device:
    """The exoskeleton's geometry and mass per leg, at one size setting.

    Attributes:
        lengths: Link lengths a₁…a₅ [m] (a₃ thigh link, a₄ shank link, adjustable).
        masses: Link masses [kg] (Table 3).
        thigh_range: Adjustment range of the thigh link [m].
        shank_range: Adjustment range of the shank link, knee to sole [m].
        height_range: User heights the device is designed for [m].
        leg_length_range: User leg lengths the device is designed for [m].
    """

    lengths: tuple[float, float, float, float, float]
    masses: tuple[float, float, float, float, float]
    thigh_range: Range = Range(0.290, 0.420)
    shank_range: Range = Range(0.360, 0.490)
    height_range: Range = Range(1.15, 1.48)
    leg_length_range: Range = Range(0.65, 0.91)

    @classmethod
    def paper(cls) -> Device:
        """The device of Table 3 at its nominal setting (the 10-year-old boy)."""
        rows = read_table("device_table3.csv")
        return cls(
            tuple(float(r["length_mm"]) / 1000 for r in rows),
            tuple(float(r["mass_kg"]) for r in rows),
        )

    @property
    def total_mass(self) -> float:
        """Both legs [kg]."""
        return 2.0 * sum(self.masses)

    def fit(self, subject: Subject) -> Device:
        """Set the thigh and shank links for ``subject``.

        Raises:
            DeviceFitError: The child's height, leg length, upper or lower leg length lies
                outside the device's range; the message names the quantity and both values.
        """
        self.height_range.check("height", subject.height)
        self.leg_length_range.check("leg_length", subject.leg_length)
        self.thigh_range.check("upper_leg_length", subject.upper_leg_length)
        self.shank_range.check("lower_leg_length", subject.lower_leg_length)
        lengths = list(self.lengths)
        lengths[2] = subject.upper_leg_length
        lengths[3] = subject.shank_length
        return replace(self, lengths=tuple(lengths))

    def link_inertias(
        self, hip_links: tuple[LinkInertia, LinkInertia], heel: float = 0.0
    ) -> list[LinkInertia]:
        """The device's own mass properties per link, in D–H frame i [kg, m, kg·m²].

        Links 1–2 (hip housings) are taken as given (``hip_links``, from the published model,
        where the child has no mass); links 3–5 are estimated from their shape (data file
        ``device_table3.csv``): a solid cylinder along the link for thigh and shank, a plate for
        the foot, each with its centre of mass at its midpoint on the joint line. The foot
        plate reaches from ``heel`` behind the ankle to the toe end a₅ ahead of it.

        Args:
            hip_links: The hip housings' links 1–2.
            heel: How far the foot plate extends behind the ankle axis [m] (the child's heel).
        """
        rows = read_table("device_table3.csv")
        links = list(hip_links)
        for i in (2, 3, 4):
            row, a, m = rows[i], self.lengths[i], self.masses[i]
            if i == 4:
                start = -float(heel)
                com = np.array([-a + (start + a) / 2.0, 0.0, 0.0])
                a = a - start  # the plate's length, heel to toe
            else:
                com = np.array([-a / 2.0, 0.0, 0.0])
            if row["shape"] == "cylinder":
                tensor = solid_cylinder(m, a, float(row["radius_mm"]) / 1000, axis=0)
            else:
                w, t = float(row["width_mm"]) / 1000, float(row["thickness_mm"]) / 1000
                # plate: length along x, thickness along y (vertical), width along z
                tensor = np.diag(
                    [m * (t**2 + w**2) / 12, m * (a**2 + w**2) / 12, m * (a**2 + t**2) / 12]
                )
            links.append(LinkInertia(m, com, tensor))
        return links
