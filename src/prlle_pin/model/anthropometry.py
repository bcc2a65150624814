"""A child's body: segment lengths, masses, centres of mass and inertias from height, mass and age.

Sources (each a data file with its citation): segment lengths from the paper's Table 1
(50th-percentile children, Whitley et al. 2009 / Fryar et al. 2012) as proportions of height,
interpolated in height between the 8-year-old girl and the 12-year-old boy; segment mass fractions
from Jensen (1986, 1989) interpolated in age; centre-of-mass positions and radii of gyration from
de Leva (1996) by sex; preset masses from the CDC 2000 BMI-for-age 50th percentile. Other
segment tables can be chosen (``segments``): de Leva's own adult mass fractions, or Dempster's
(1955) as tabulated by Winter (2009). The foot extends from the heel, behind the ankle, to the
toe tip (``data/foot_geometry.csv``), and its centre of mass lies where the chosen table puts it
on that table's own endpoints (de Leva: heel to toe tip; Dempster: lateral malleolus to the
second metatarsal head).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..tables import read_table

SEXES = ("female", "male")
SEGMENTS = ("thigh", "shank", "foot")
#: Anthropometric tables a subject's segments can come from (``Subject.segments``).
SEGMENT_TABLES = ("jensen", "deleva", "dempster")
#: Ankle joint height above the sole as a fraction of stature (Winter 2009, Fig. 4.1: 0.039 H).
ANKLE_HEIGHT_FRACTION = 0.039
AGE_RANGE = (4.0, 18.0)
HEIGHT_RANGE = (0.5, 2.2)
MASS_RANGE = (8.0, 150.0)
#: Plausible body mass index [kg/m²] for children the growth charts describe: the CDC 2000
#: BMI-for-age curves for ages 4–18 span about 13–32 kg/m² from the 3rd to 1.2 × the 95th
#: percentile; a wider band is accepted, beyond it the numbers are a typing error.
BMI_RANGE = (10.0, 40.0)


@dataclass(frozen=True)
class Segment:
    """One body segment in its own axes (x along the segment, proximal to distal).

    Attributes:
        name: ``thigh``, ``shank`` or ``foot``.
        length: Segment length [m].
        mass: Segment mass [kg].
        com_fraction: Centre of mass from the proximal end, as a fraction of ``length``.
        inertia_diag: Centroidal moments about (longitudinal, sagittal, transverse) axes [kg·m²].
        start: Position of the table's proximal endpoint along the segment, from the proximal
            joint [m] (0 for thigh and shank; the foot's heel lies behind the ankle: < 0).
    """

    name: str
    length: float
    mass: float
    com_fraction: float
    inertia_diag: tuple[float, float, float]
    start: float = 0.0

    @property
    def com_from_joint(self) -> float:
        """Centre of mass along the segment from its proximal joint [m]."""
        return self.start + self.com_fraction * self.length


@dataclass(frozen=True)
class Subject:
    """A child to be fitted with the exoskeleton.

    Attributes:
        age: Age [years].
        sex: ``"female"`` or ``"male"``.
        height: Standing height [m].
        mass: Body mass [kg].
        name: A label for reports.
        segments: The anthropometric table: ``"jensen"`` (Jensen's children's mass fractions
            with de Leva's centres of mass and radii of gyration; the default), ``"deleva"``
            (de Leva 1996, adult) or ``"dempster"`` (Dempster 1955 as tabulated by Winter 2009).
    """

    age: float
    sex: str
    height: float
    mass: float
    name: str = "subject"
    segments: str = "jensen"

    def __post_init__(self) -> None:
        _in_range("age", self.age, AGE_RANGE, "years")
        if self.sex not in SEXES:
            raise ParameterError("sex", self.sex, f"one of {', '.join(SEXES)}")
        if self.segments not in SEGMENT_TABLES:
            raise ParameterError("segments", self.segments, f"one of {', '.join(SEGMENT_TABLES)}")
        _in_range("height", self.height, HEIGHT_RANGE, "m")
        _in_range("mass", self.mass, MASS_RANGE, "kg")
        if not isinstance(self.name, str) or not self.name.strip():
            raise ParameterError("name", self.name, "a non-empty text label")
        bmi = self.mass / self.height**2
        if not BMI_RANGE[0] <= bmi <= BMI_RANGE[1]:
            raise ParameterError(
                "mass",
                self.mass,
                f"a body mass index in [{BMI_RANGE[0]:g}, {BMI_RANGE[1]:g}] kg/m² at height "
                f"{self.height:g} m, i.e. {BMI_RANGE[0] * self.height**2:.1f}–"
                f"{BMI_RANGE[1] * self.height**2:.1f} kg (this child's BMI is {bmi:.1f})",
            )

    @classmethod
    def preset(cls, name: str) -> Subject:
        """The paper's subjects: ``girl8``, ``boy10`` (nominal, 1.33 m, 38.0 kg), ``boy12``."""
        if name not in PRESETS:
            raise ParameterError("subject", name, f"one of {', '.join(PRESETS)}")
        return PRESETS[name]

    # -- dimensions ---------------------------------------------------------------------------
    def _table1_ratio(self, column: str) -> float:
        rows = {r["row"]: r for r in read_table("children_table1.csv")}
        h0, h1 = float(rows["girl8"]["H_cm"]) / 100, float(rows["boy12"]["H_cm"]) / 100
        r0 = float(rows["girl8"][column]) / float(rows["girl8"]["H_cm"])
        r1 = float(rows["boy12"][column]) / float(rows["boy12"]["H_cm"])
        return float(np.interp(self.height, [h0, h1], [r0, r1]))

    @property
    def upper_leg_length(self) -> float:
        """Hip to knee (Table 1's ULL) [m]."""
        return self._table1_ratio("ULL_cm") * self.height

    @property
    def lower_leg_length(self) -> float:
        """Knee to sole (Table 1's LLL) [m]."""
        return self._table1_ratio("LLL_cm") * self.height

    @property
    def leg_length(self) -> float:
        """Hip to sole, ULL + LLL [m]."""
        return self.upper_leg_length + self.lower_leg_length

    @property
    def foot_length(self) -> float:
        """Heel to toe tip (Table 1's FL) [m]."""
        return self._table1_ratio("FL_cm") * self.height

    def foot_landmark(self, landmark: str) -> float:
        """A landmark's distance from the heel along the foot [m]: ``ankle`` or ``mt2_head``."""
        rows = {
            r["landmark"]: float(r["fraction_from_heel"]) for r in read_table("foot_geometry.csv")
        }
        if landmark not in rows:
            raise ParameterError("landmark", landmark, f"one of {', '.join(rows)}")
        return rows[landmark] * self.foot_length

    @property
    def heel_to_ankle(self) -> float:
        """Heel to ankle joint centre along the foot [m]."""
        return self.foot_landmark("ankle")

    @property
    def ankle_height(self) -> float:
        """Ankle joint centre above the sole [m]."""
        return ANKLE_HEIGHT_FRACTION * self.height

    @property
    def shank_length(self) -> float:
        """Knee to ankle joint centre [m]."""
        return self.lower_leg_length - self.ankle_height

    # -- mass properties ------------------------------------------------------------------------
    def mass_fraction(self, segment: str) -> float:
        """The segment's fraction of body mass from the chosen table (``segments``).

        Jensen's is linear in age between 6 and 12 years and held outside; de Leva's (by sex)
        and Dempster's are adult fractions.
        """
        if self.segments == "dempster":
            return float(_dempster(segment)["mass_fraction"])
        if self.segments == "deleva":
            return float(_deleva(self.sex, segment)["mass_fraction"])
        rows = read_table("segments_jensen.csv")
        ages = [float(r["age_years"]) for r in rows]
        values = [float(r[f"{segment}_pct"]) / 100.0 for r in rows]
        return float(np.interp(self.age, ages, values))

    def segment(self, name: str) -> Segment:
        """Length, mass, CoM and centroidal inertia of ``thigh``, ``shank`` or ``foot``.

        Lengths are the chosen table's own endpoints: hip to knee, knee to ankle, and for the
        foot heel to toe tip (de Leva, Jensen) or lateral malleolus to the second metatarsal
        head (Dempster), with ``start`` placing that endpoint relative to the ankle.
        """
        if name not in SEGMENTS:
            raise ParameterError("segment", name, f"one of {', '.join(SEGMENTS)}")
        length = {
            "thigh": self.upper_leg_length,
            "shank": self.shank_length,
            "foot": self.foot_length,
        }[name]
        start = -self.heel_to_ankle if name == "foot" else 0.0
        mass = self.mass_fraction(name) * self.mass
        deleva = _deleva(self.sex, name)
        if self.segments == "dempster":
            row = _dempster(name)
            longitudinal = float(row["r_longitudinal"]) * length  # de Leva's, on its length
            if name == "foot":
                start = 0.0  # lateral malleolus, at the ankle
                length = self.foot_landmark("mt2_head") - self.heel_to_ankle
            r_cm = float(row["r_cm"]) * length
            radii = (longitudinal, r_cm, r_cm)
            com_fraction = float(row["com_fraction"])
        else:
            radii = tuple(
                float(deleva[k]) * length for k in ("r_longitudinal", "r_sagittal", "r_transverse")
            )
            com_fraction = float(deleva["com_fraction"])
        inertia = tuple(mass * r**2 for r in radii)
        return Segment(name, length, mass, com_fraction, inertia, start)


def _deleva(sex: str, segment: str):
    return next(
        r
        for r in read_table("segments_deleva1996.csv")
        if r["sex"] == sex and r["segment"] == segment
    )


def _dempster(segment: str):
    return next(r for r in read_table("segments_dempster_winter.csv") if r["segment"] == segment)


def _in_range(field: str, value: float, bounds: tuple[float, float], unit: str) -> None:
    low, high = bounds
    is_number = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if not (is_number and low <= float(value) <= high):
        raise ParameterError(field, value, f"a number in [{low:g}, {high:g}] {unit}")


def _preset_mass(name: str) -> float:
    row = next(r for r in read_table("growth_cdc2000.csv") if r["preset"] == name)
    return round(float(row["bmi_p50_kg_m2"]) * float(row["height_m"]) ** 2, 2)


PRESETS: dict[str, Subject] = {
    "girl8": Subject(8.0, "female", 1.236, _preset_mass("girl8"), name="girl8"),
    "boy10": Subject(10.0, "male", 1.33, 38.0, name="boy10"),
    "boy12": Subject(12.0, "male", 1.41, _preset_mass("boy12"), name="boy12"),
}
