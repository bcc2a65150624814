"""Populations of children drawn from the CDC 2000 growth charts (height- and BMI-for-age LMS).

A population spec such as ``"age=8-12,n=1000,sex=both,seed=1"`` draws ``n`` children
reproducibly from ``seed``: the exact age uniform from the lower age's birthday to the day before
the birthday after the upper age (``8-12``: 8.0 ≤ age < 13.0 years), the sex half and half
(``both``: the first ``n // 2`` children female, the rest male, before the draw order is
shuffled) or one, the height from stature-for-age and the BMI from BMI-for-age by their LMS
parameters at two independent standard-normal percentiles z_h, z_b:
X = M (1 + L S z)^(1/L) with L, M, S interpolated linearly in age (months) between the CDC
rows; the body mass is BMI × height². Children the device cannot fit are kept in the draw and
reported by `fit_population`, never dropped silently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import DeviceFitError, ParameterError
from ..tables import read_table
from .anthropometry import Subject

TABLE = "growth_lms_cdc2000.csv"
MEASURES = ("height", "bmi")
#: The sexes a population may draw.
POPULATION_SEXES = ("both", "female", "male")
_CDC_SEX = {"male": "1", "female": "2"}
#: The largest population one spec may draw.
MAX_CHILDREN = 1_000_000
_FIELDS = ("age", "n", "sex", "seed")


@dataclass(frozen=True)
class PopulationSpec:
    """What to draw.

    Attributes:
        age_low: Lower age [years, whole]: children from this birthday on.
        age_high: Upper age [years, whole]: children up to the day before their next birthday.
        n: Number of children.
        sex: ``"both"`` (half and half), ``"female"`` or ``"male"``.
        seed: Seed of the random generator (numpy's default PCG64).
    """

    age_low: int
    age_high: int
    n: int
    sex: str = "both"
    seed: int = 0

    def __post_init__(self) -> None:
        low, high = age_bounds()
        for name, value in (("age", self.age_low), ("age", self.age_high)):
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value < high:
                raise ParameterError(
                    name, value, f"whole years in {low}–{high - 1} (the bundled CDC rows)"
                )
        if self.age_high < self.age_low:
            raise ParameterError("age", f"{self.age_low}-{self.age_high}", "low-high, low ≤ high")
        if isinstance(self.n, bool) or not isinstance(self.n, int) or not 1 <= self.n:
            raise ParameterError("n", self.n, "a positive whole number of children")
        if self.n > MAX_CHILDREN:
            raise ParameterError("n", self.n, f"at most {MAX_CHILDREN} children")
        if self.sex not in POPULATION_SEXES:
            raise ParameterError("sex", self.sex, f"one of {', '.join(POPULATION_SEXES)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "a non-negative whole number")

    def text(self) -> str:
        """The spec in the command line's form (parses back to an equal spec)."""
        return f"age={self.age_low}-{self.age_high},n={self.n},sex={self.sex},seed={self.seed}"


def _whole(field: str, text: str, allowed: str) -> int:
    try:
        return int(text.strip())
    except ValueError:
        raise ParameterError(field, text, allowed) from None


def parse_population(text: str) -> PopulationSpec:
    """Parse ``"age=8-12,n=1000,sex=both,seed=1"`` (``sex`` and ``seed`` optional).

    Raises:
        ParameterError: Naming the first bad or missing field.
    """
    if not isinstance(text, str) or not text.strip():
        raise ParameterError("population", text, "age=LOW-HIGH,n=N[,sex=both|female|male][,seed=S]")
    fields: dict[str, str] = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in _FIELDS:
            raise ParameterError("population", item.strip(), f"fields {', '.join(_FIELDS)}")
        if key in fields:
            raise ParameterError(key, value.strip(), "given once")
        fields[key] = value.strip()
    for key in ("age", "n"):
        if key not in fields:
            raise ParameterError(key, None, f"a value in the population spec ({key}=…)")
    low_text, dash, high_text = fields["age"].partition("-")
    allowed = "LOW-HIGH in whole years, e.g. 8-12"
    low = _whole("age", fields["age"], allowed) if not dash else _whole("age", low_text, allowed)
    high = low if not dash else _whole("age", high_text, allowed)
    return PopulationSpec(
        low,
        high,
        _whole("n", fields["n"], "a positive whole number of children"),
        fields.get("sex", "both"),
        _whole("seed", fields.get("seed", "0"), "a non-negative whole number"),
    )


def _lms_rows(measure: str, sex: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rows = [r for r in read_table(TABLE) if r["measure"] == measure and r["sex"] == _CDC_SEX[sex]]
    table = np.array([[float(r[k]) for k in ("agemos", "L", "M", "S")] for r in rows])
    table = table[np.argsort(table[:, 0])]
    return table[:, 0], table[:, 1], table[:, 2], table[:, 3]


def age_bounds() -> tuple[int, int]:
    """Whole ages [years] the bundled rows cover: (first birthday, last birthday + 1)."""
    ages = [float(r["agemos"]) for r in read_table(TABLE)]
    return math.ceil((min(ages) - 0.5) / 12.0), math.floor((max(ages) + 0.5) / 12.0)


def lms(measure: str, sex: str, age: np.ndarray | float) -> tuple[np.ndarray, ...]:
    """L, M, S of ``measure`` (``height`` [cm], ``bmi`` [kg/m²]) at exact ``age`` [years].

    Linear in age between the CDC rows (each at the middle of its month, agemos = k + 0.5),
    held at the first and last row within half a month of the table's ends.
    """
    if measure not in MEASURES:
        raise ParameterError("measure", measure, f"one of {', '.join(MEASURES)}")
    if sex not in _CDC_SEX:
        raise ParameterError("sex", sex, "female or male")
    months, ls, ms, ss = _lms_rows(measure, sex)
    x = np.asarray(age, dtype=float) * 12.0
    if np.any(x < months[0] - 0.5 - 1e-9) or np.any(x > months[-1] + 0.5 + 1e-9):
        raise ParameterError(
            "age",
            age,
            f"{(months[0] - 0.5) / 12:g}–{(months[-1] + 0.5) / 12:g} years (the bundled CDC rows)",
        )
    return tuple(np.interp(x, months, column) for column in (ls, ms, ss))


def lms_value(l_: np.ndarray, m: np.ndarray, s: np.ndarray, z: np.ndarray) -> np.ndarray:
    """X = M (1 + L S z)^(1/L) (M exp(S z) where L = 0) at standard-normal z."""
    l_, m, s, z = (np.asarray(a, dtype=float) for a in (l_, m, s, z))
    small = np.abs(l_) < 1e-12
    safe = np.where(small, 1.0, l_)
    return np.where(small, m * np.exp(s * z), m * (1.0 + safe * s * z) ** (1.0 / safe))


@dataclass(frozen=True)
class Unfit:
    """A drawn child that is not simulated: outside the charts' plausible range or the device's.

    Attributes:
        name: The child's label.
        age: Age [years].
        sex: ``"female"`` or ``"male"``.
        height: Standing height [m].
        mass: Body mass [kg] (NaN where the LMS curve is undefined at the drawn percentile).
        reason: Why (the `ParameterError` or `DeviceFitError` message).
    """

    name: str
    age: float
    sex: str
    height: float
    mass: float
    reason: str


def draw_population(spec: PopulationSpec | str) -> tuple[list[Subject], list[Unfit]]:
    """The children of ``spec``, named ``c0000``, ``c0001``, … in draw order.

    Each child's age, sex, height percentile z_h and BMI percentile z_b come from one stream
    of numpy's PCG64 seeded with ``spec.seed`` (z_h and z_b independent standard normals).
    The BMI-for-age curves have L ≈ −2 to −3, so their upper tail is steep and beyond
    z = −1/(L S) (about +3.3 SD) undefined; a draw there, or one whose body mass index lies
    outside the range `Subject` accepts, is returned in the second list with the reason
    (n counts every drawn child; none is dropped silently).

    Returns:
        The children, and the drawn children that are not valid subjects.
    """
    if isinstance(spec, str):
        spec = parse_population(spec)
    rng = np.random.default_rng(spec.seed)
    n = spec.n
    ages = rng.uniform(float(spec.age_low), float(spec.age_high + 1), n)
    ages = np.minimum(ages, np.nextafter(float(spec.age_high + 1), 0.0))
    if spec.sex == "both":
        sexes = np.array(["female"] * (n // 2) + ["male"] * (n - n // 2))
        rng.shuffle(sexes)
    else:
        sexes = np.array([spec.sex] * n)
    z = rng.standard_normal((n, 2))
    heights = np.empty(n)
    bmis = np.empty(n)
    with np.errstate(invalid="ignore"):
        for sex in ("female", "male"):
            pick = sexes == sex
            if not pick.any():
                continue
            heights[pick] = lms_value(*lms("height", sex, ages[pick]), z[pick, 0]) / 100.0
            bmis[pick] = lms_value(*lms("bmi", sex, ages[pick]), z[pick, 1])
    width = max(4, len(str(n - 1)))
    children, rejected = [], []
    for i in range(n):
        name = f"c{i:0{width}d}"
        age, sex, height = float(ages[i]), str(sexes[i]), float(heights[i])
        mass = float(bmis[i] * heights[i] ** 2)
        if not (np.isfinite(height) and np.isfinite(mass)):
            rejected.append(
                Unfit(
                    name,
                    age,
                    sex,
                    height,
                    mass,
                    f"percentiles z = ({z[i, 0]:.3f}, {z[i, 1]:.3f}) lie beyond the LMS curves' "
                    "range (1 + L S z ≤ 0)",
                )
            )
            continue
        try:
            children.append(Subject(age, sex, height, mass, name=name))
        except ParameterError as exc:
            rejected.append(Unfit(name, age, sex, height, mass, f"outside the charts: {exc}"))
    return children, rejected


def fit_population(children: list[Subject], device=None) -> tuple[list[Subject], list[Unfit]]:
    """Split drawn children into those ``device`` fits and those it cannot (with the reason).

    Args:
        children: Drawn children.
        device: A `Device` (default the paper's); the seam for device files (``--device``).
    """
    from .device import Device

    device = Device.paper() if device is None else device
    fits, unfit = [], []
    for child in children:
        try:
            device.fit(child)
        except DeviceFitError as exc:
            unfit.append(
                Unfit(child.name, child.age, child.sex, child.height, child.mass, str(exc))
            )
        else:
            fits.append(child)
    return fits, unfit
