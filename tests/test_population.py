"""Population draws from the CDC 2000 growth charts."""

import numpy as np
import pytest

from prlle_pin.errors import ParameterError
from prlle_pin.model.population import (
    PopulationSpec,
    draw_population,
    fit_population,
    lms,
    lms_value,
    parse_population,
)
from prlle_pin.tables import read_table


def test_parse_round_trip():
    """A spec parses to its fields and its text form parses back to an equal spec."""
    spec = parse_population("age=8-12,n=1000,sex=both,seed=1")
    assert spec == PopulationSpec(8, 12, 1000, "both", 1)
    assert parse_population(spec.text()) == spec
    assert parse_population("age=9,n=3") == PopulationSpec(9, 9, 3, "both", 0)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("age=8-12", "n"),
        ("n=10", "age"),
        ("age=3-12,n=10", "age"),
        ("age=8-14,n=10", "age"),
        ("age=12-8,n=10", "age"),
        ("age=8-x,n=10", "age"),
        ("age=8-12,n=0", "n"),
        ("age=8-12,n=ten", "n"),
        ("age=8-12,n=10,sex=girls", "sex"),
        ("age=8-12,n=10,seed=-1", "seed"),
        ("age=8-12,n=10,colour=red", "population"),
        ("age=8-12,n=10,n=11", "n"),
    ],
)
def test_bad_specs_name_the_field(text, field):
    """Every malformed spec is refused with a ParameterError naming the offending field."""
    with pytest.raises(ParameterError) as info:
        parse_population(text)
    assert info.value.field == field


def test_lms_reproduces_the_cdc_rows():
    """At a CDC row's age the LMS median is that row's M and z = 0 gives M."""
    row = next(
        r
        for r in read_table("growth_lms_cdc2000.csv")
        if r["measure"] == "height" and r["sex"] == "1" and r["agemos"] == "120.5"
    )
    l_, m, s = lms("height", "male", 120.5 / 12.0)
    assert m == pytest.approx(float(row["M"]), rel=1e-12)
    assert lms_value(l_, m, s, 0.0) == pytest.approx(float(row["M"]), rel=1e-12)
    # the CDC's published P95 of this row (statage.csv) from its L, M, S at z = 1.6448536
    assert lms_value(l_, m, s, 1.6448536269514722) == pytest.approx(149.9053151, abs=1e-4)


def test_preset_masses_come_from_the_same_bmi_chart():
    """The BMI-for-age median of the LMS rows equals the P50 the presets' masses use."""
    for row in read_table("growth_cdc2000.csv"):
        _, m, _ = lms("bmi", row["sex"], float(row["agemos"]) / 12.0)
        assert m == pytest.approx(float(row["bmi_p50_kg_m2"]), rel=1e-9)


def test_draw_is_reproducible_and_balanced():
    """The same seed gives the same children; both sexes are half and half; ages in range."""
    a = draw_population("age=8-12,n=101,seed=7")[0]
    b = draw_population("age=8-12,n=101,seed=7")[0]
    c = draw_population("age=8-12,n=101,seed=8")[0]
    assert a == b and a != c
    sexes = [k.sex for k in a]
    assert sexes.count("female") == 50 and sexes.count("male") == 51
    assert all(8.0 <= k.age < 13.0 for k in a)
    assert len({k.name for k in a}) == 101
    assert {k.sex for k in draw_population("age=10,n=20,sex=male")[0]} == {"male"}


def test_draw_matches_the_chart_medians():
    """Per sex and whole year, the sample medians of height and BMI lie within 4 standard errors of the LMS medians."""
    children, rejected = draw_population("age=8-12,n=20000,sex=both,seed=3")
    assert len(children) + len(rejected) == 20000
    # only the steep upper tail of BMI-for-age leaves the charts' plausible range
    assert len(rejected) < 0.005 * 20000
    for u in rejected:
        assert not (u.mass / u.height**2 <= 40.0)
    ages = np.array([k.age for k in children])
    sexes = np.array([k.sex for k in children])
    heights_cm = np.array([k.height for k in children]) * 100.0
    bmis = np.array([k.mass / k.height**2 for k in children])
    z_h, z_b = np.full(len(children), np.nan), np.full(len(children), np.nan)
    for sex in ("female", "male"):
        pick = sexes == sex
        # back to each child's z by the LMS inverse: z = ((X/M)^L − 1) / (L S)
        for measure, values, out in (("height", heights_cm, z_h), ("bmi", bmis, z_b)):
            l_, m, s = lms(measure, sex, ages[pick])
            out[pick] = ((values[pick] / m) ** l_ - 1.0) / (l_ * s)
    # each z is standard normal, the two independent
    assert abs(np.mean(z_h)) < 4 / np.sqrt(len(z_h)) and abs(np.std(z_h) - 1) < 0.03
    assert abs(np.mean(z_b)) < 4 / np.sqrt(len(z_b)) and abs(np.std(z_b) - 1) < 0.03
    assert abs(np.corrcoef(z_h, z_b)[0, 1]) < 4 / np.sqrt(len(z_h))
    heights = np.array([k.height for k in children]) * 100.0
    for sex in ("female", "male"):
        for year in range(8, 13):
            pick = (sexes == sex) & (np.floor(ages) == year)
            n = int(pick.sum())
            # the median of a drawn year is the chart's median at the sample's ages, on average;
            # standard error of a sample median: 1.2533 σ / √n
            for values, measure in (
                (heights[pick], "height"),
                (
                    np.array(
                        [children[i].mass / children[i].height ** 2 for i in np.where(pick)[0]]
                    ),
                    "bmi",
                ),
            ):
                _, m, s = lms(measure, sex, ages[pick])
                expected = np.median(m)
                sigma = np.median(m * s)
                assert (
                    abs(np.median(values) - expected)
                    < 4 * 1.2533 * sigma / np.sqrt(n) + 0.01 * sigma
                )


def test_unfit_children_are_listed_not_dropped():
    """Every drawn child is either fitted or listed with the device's reason; none vanish."""
    children, rejected = draw_population("age=8-12,n=300,seed=1")
    fits, unfit = fit_population(children)
    assert len(fits) + len(unfit) + len(rejected) == 300
    assert {k.name for k in fits} | {u.name for u in unfit} == {k.name for k in children}
    assert all("does not fit" in u.reason for u in unfit)
