"""Desired gait trajectories: the paper's Fourier gait, CSV gaits, mirroring and filtering."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from prlle_pin import GaitError
from prlle_pin.errors import ParameterError
from prlle_pin.naming import JOINTS, SIDES
from prlle_pin.sim.gait import MIRRORED_JOINTS, GaitTrajectory

REFERENCE_TABLE = (
    Path(__file__).resolve().parents[1].parent
    / "shared"
    / "reference"
    / "plle_sim_desired_trajectory.csv"
)
SIGNS = np.array([-1.0 if j in MIRRORED_JOINTS else 1.0 for j in JOINTS])
FRONTAL, TRANSVERSE = JOINTS.index("hip_frontal"), JOINTS.index("hip_transverse")
T = np.linspace(-7.3, 23.1, 1217)  # several cycles, negative times included
PAPER = GaitTrajectory.paper()
LEFT_JOINTS = ("hip_frontal", "hip_sagittal", "knee", "ankle")  # hip_transverse left out


def write_csv(path: Path, header: list[str], rows) -> Path:
    """Write a CSV of the given header and rows (cells converted with str)."""
    lines = [",".join(header)] + [",".join(str(c) for c in row) for row in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def num(x: float) -> str:
    """A float's shortest exact text."""
    return repr(float(x))


def paper_csv(path: Path, n: int = 50, *, degrees: bool = True, wiggle: float = 0.0) -> Path:
    """The paper gait's left leg sampled at n points of one cycle, optionally with a 10 Hz wiggle."""
    t = np.arange(n) * PAPER.period / n
    q = PAPER.desired(t, "left")[0] + wiggle * np.sin(2 * np.pi * 10.0 * t)[:, None]
    q = np.degrees(q) if degrees else q
    cols = [JOINTS.index(j) for j in LEFT_JOINTS]
    rows = [[num(ti)] + [num(qi[c]) for c in cols] for ti, qi in zip(t, q, strict=True)]
    return write_csv(path, ["t", *LEFT_JOINTS], rows)


def max_deg(x: np.ndarray) -> float:
    return float(np.degrees(np.abs(x).max()))


def test_right_leg_is_left_shifted_half_cycle_with_sagittal_signs_flipped():
    """Right q, v, a equal the left's at t + T/2 with hip sagittal/knee/ankle negated, hip frontal not, hip transverse ≡ 0."""
    assert set(MIRRORED_JOINTS) == {"hip_sagittal", "knee", "ankle"}
    for gait in (PAPER, GaitTrajectory.paper(7.0), GaitTrajectory.paper(butterworth=True)):
        right = gait.desired(T, "right")
        left = gait.desired(T + gait.period / 2, "left")
        for r, lf in zip(right, left, strict=True):
            np.testing.assert_allclose(r, SIGNS * lf, atol=1e-12)
            assert np.all(r[:, TRANSVERSE] == 0.0) and np.all(lf[:, TRANSVERSE] == 0.0)
        np.testing.assert_allclose(right[0][:, FRONTAL], left[0][:, FRONTAL], atol=1e-12)
        assert np.abs(left[0][:, FRONTAL]).max() > 0.01  # so "not flipped" is a real check


@pytest.mark.parametrize("kind", ["fourier", "fourier_fast", "spline", "butterworth"])
def test_velocity_and_acceleration_match_finite_differences(kind, tmp_path):
    """Analytic q̇ and q̈ agree with central differences of q (h = 1e-4 s)."""
    gait = {
        "fourier": lambda: PAPER,
        "fourier_fast": lambda: GaitTrajectory.paper(2.5),
        "spline": lambda: GaitTrajectory.from_csv(paper_csv(tmp_path / "g.csv")),
        "butterworth": lambda: GaitTrajectory.paper(butterworth=True),
    }[kind]()
    for side in SIDES:
        q, v, a = gait.desired(T, side)
        h = 1e-4
        v_fd = (gait.desired(T + h, side)[0] - gait.desired(T - h, side)[0]) / (2 * h)
        a_fd = (gait.desired(T + h, side)[0] - 2 * q + gait.desired(T - h, side)[0]) / h**2
        scale_v, scale_a = np.abs(v).max(), np.abs(a).max()
        assert np.abs(v - v_fd).max() < 1e-6 * scale_v
        assert np.abs(a - a_fd).max() < 1e-4 * scale_a


@pytest.mark.parametrize("cycle", [10.0, 7.5, 1.2])
def test_trajectory_is_periodic(cycle, tmp_path):
    """q, q̇ and q̈ repeat after one period, for the Fourier and the spline gaits."""
    gaits = [GaitTrajectory.paper(cycle), GaitTrajectory.from_csv(paper_csv(tmp_path / "g.csv"))]
    for gait in gaits:
        for side in SIDES:
            for x, y in zip(
                gait.desired(T, side), gait.desired(T + gait.period, side), strict=True
            ):
                np.testing.assert_allclose(x, y, atol=1e-9)
            for x, y in zip(
                gait.desired(T, side), gait.desired(T - 3 * gait.period, side), strict=True
            ):
                np.testing.assert_allclose(x, y, atol=1e-9)


def test_half_cycle_duration_doubles_velocities_and_quadruples_accelerations():
    """cycle_duration = 5 s plays the same angles twice as fast: q̇ ×2 (amplitude too), q̈ ×4."""
    fast = GaitTrajectory.paper(cycle_duration=5.0)
    assert fast.period == 5.0
    for side in SIDES:
        q5, v5, a5 = fast.desired(T, side)
        q10, v10, a10 = PAPER.desired(2 * T, side)
        np.testing.assert_allclose(q5, q10, atol=1e-12)
        np.testing.assert_allclose(v5, 2 * v10, atol=1e-12)
        np.testing.assert_allclose(a5, 4 * a10, atol=1e-11)
        t5, t10 = np.linspace(0, 5, 2001), np.linspace(0, 10, 2001)
        amp5 = np.abs(fast.desired(t5, side)[1]).max(axis=0)
        amp10 = np.abs(PAPER.desired(t10, side)[1]).max(axis=0)
        np.testing.assert_allclose(amp5, 2 * amp10, rtol=1e-9)


def test_scalar_time_gives_joint_vectors_equal_to_array_rows():
    """A scalar t gives (5,) arrays equal to the matching row of the vectorised call, any shape of t."""
    for gait in (PAPER, GaitTrajectory.paper(butterworth=True)):
        for side in SIDES:
            rows = gait.desired(T[:40], side)
            for k in range(40):
                for scalar, row in zip(gait.desired(float(T[k]), side), rows, strict=True):
                    assert scalar.shape == (5,)
                    np.testing.assert_allclose(scalar, row[k], rtol=1e-13, atol=1e-15)
            grid = gait.desired(T[:12].reshape(3, 4), side)
            assert all(x.shape == (3, 4, 5) for x in grid)
            np.testing.assert_allclose(grid[2].reshape(12, 5), rows[2][:12], atol=1e-15)
    both = PAPER.desired_both(0.3)
    assert set(both) == set(SIDES)


def test_csv_round_trip_of_fifty_samples_in_degrees_matches_fourier_gait(tmp_path):
    """50 samples in degrees, reloaded with a periodic spline, match the Fourier gait to < 0.05° on both legs."""
    path = paper_csv(tmp_path / "gait.csv", 50)
    auto = GaitTrajectory.from_csv(path)
    explicit = GaitTrajectory.from_csv(path, units="deg")
    assert auto.period == pytest.approx(10.0)
    assert "(deg)" in auto.source
    t = np.linspace(0, 20, 4001)
    for side in SIDES:
        err = max_deg(auto.desired(t, side)[0] - PAPER.desired(t, side)[0])
        assert err < 0.05
        np.testing.assert_array_equal(explicit.desired(t, side)[0], auto.desired(t, side)[0])
        assert np.all(auto.desired(t, side)[0][:, TRANSVERSE] == 0.0)
    rad = GaitTrajectory.from_csv(paper_csv(tmp_path / "rad.csv", 50, degrees=False))
    assert "(rad)" in rad.source
    np.testing.assert_allclose(rad.desired(t, "left")[0], auto.desired(t, "left")[0], atol=1e-12)


def test_csv_with_both_legs_prefixed_gives_both_explicitly(tmp_path):
    """Columns right.* and left.* are used as given: no leg is derived, whatever side/mirror say."""
    t = np.arange(60) * 10.0 / 60
    header, cols = ["t"], [t]
    for side in SIDES:
        q = PAPER.desired(t, side)[0]
        for j in LEFT_JOINTS:
            header.append(f"{side}.{j}")
            cols.append(q[:, JOINTS.index(j)])
    path = write_csv(tmp_path / "both.csv", header, np.column_stack(cols).tolist())
    gait = GaitTrajectory.from_csv(path, units="rad", side="right", mirror=False)
    tt = np.linspace(0, 10, 501)
    for side in SIDES:
        assert max_deg(gait.desired(tt, side)[0] - PAPER.desired(tt, side)[0]) < 0.05


def test_mirror_false_only_shifts_and_right_leg_file_builds_left(tmp_path):
    """mirror=False derives the other leg by the half-cycle shift alone; a right-leg file derives the left."""
    path = paper_csv(tmp_path / "g.csv")
    plain = GaitTrajectory.from_csv(path, mirror=False)
    tt = np.linspace(0, 10, 301)
    for x, y in zip(plain.desired(tt, "right"), plain.desired(tt + 5.0, "left"), strict=True):
        np.testing.assert_allclose(x, y, atol=1e-12)
    right = GaitTrajectory.from_csv(path, side="right")
    for x, y in zip(right.desired(tt, "left"), right.desired(tt + 5.0, "right"), strict=True):
        np.testing.assert_allclose(x, SIGNS * y, atol=1e-12)


def test_closed_cycle_and_given_cycle_duration(tmp_path):
    """A last row repeating the first closes the cycle; a given cycle_duration sets the period."""
    t = np.linspace(0.0, 10.0, 41)  # t = 10 repeats t = 0
    q = PAPER.desired(t, "left")[0]
    q[-1] = q[0]
    cols = [JOINTS.index(j) for j in LEFT_JOINTS]
    rows = [[num(a)] + [num(r[c]) for c in cols] for a, r in zip(t, q, strict=True)]
    path = write_csv(tmp_path / "closed.csv", ["t", *LEFT_JOINTS], rows)
    assert GaitTrajectory.from_csv(path, units="rad").period == pytest.approx(10.0)
    assert GaitTrajectory.from_csv(path, units="rad", cycle_duration=10.0).period == 10.0
    open_path = write_csv(tmp_path / "open.csv", ["t", *LEFT_JOINTS], rows[:-1])
    assert GaitTrajectory.from_csv(open_path, units="rad").period == pytest.approx(10.0)
    assert GaitTrajectory.from_csv(open_path, units="rad", cycle_duration=12.0).period == 12.0
    with pytest.raises(GaitError, match=r"shorter than the time column's span"):
        GaitTrajectory.from_csv(open_path, units="rad", cycle_duration=9.0)
    bad = [r[:] for r in rows]
    bad[-1][3] = "0.5"
    with pytest.raises(GaitError, match=r"row 41 \(line 42\), column 'knee'.*closes the cycle"):
        GaitTrajectory.from_csv(
            write_csv(tmp_path / "bad.csv", ["t", *LEFT_JOINTS], bad),
            units="rad",
            cycle_duration=10.0,
        )


def _good_rows(n: int = 10) -> list[list[str]]:
    t = np.arange(n) * 0.5
    return [[f"{x:g}", "1.0", "20.0", "40.0", "-5.0"] for x in t]


@pytest.mark.parametrize(
    ("case", "expected"),
    [
        (
            "missing",
            [
                r"missing column\(s\) 'ankle'",
                r"the file has 't', 'hip_frontal', 'hip_sagittal', 'knee'",
            ],
        ),
        ("non_numeric", [r"row 3 \(line 4\)", r"column 'knee'", r"'abc' is not a finite number"]),
        (
            "empty_cell",
            [r"row 2 \(line 3\)", r"column 'hip_frontal'", r"'' is not a finite number"],
        ),
        ("seven", [r"has 7 samples; at least 8"]),
        (
            "non_increasing",
            [
                r"row 5 \(line 6\)",
                r"column 't'",
                r"time is not increasing: t = 1 s follows t = 1.5 s",
            ],
        ),
        ("empty", [r"the file is empty"]),
        ("no_header", [r"no header", r"holds numbers"]),
        ("short_row", [r"row 4 \(line 5\)", r"has 3 cells"]),
    ],
)
def test_bad_csv_gives_specific_error(case, expected, tmp_path):
    """Each malformed gait file raises a GaitError naming the file and the exact problem (row, column, value)."""
    header, rows = ["t", *LEFT_JOINTS], _good_rows()
    if case == "missing":
        header, rows = header[:-1], [r[:-1] for r in rows]
    elif case == "non_numeric":
        rows[2][3] = "abc"
    elif case == "empty_cell":
        rows[1][1] = ""
    elif case == "seven":
        rows = rows[:7]
    elif case == "non_increasing":
        rows[4][0] = "1"
    elif case == "no_header":
        header = rows[0]
    elif case == "short_row":
        rows[3] = rows[3][:3]
    path = tmp_path / f"{case}.csv"
    if case == "empty":
        path.write_text("# only a comment\n\n", encoding="utf-8")
    else:
        write_csv(path, header, rows)
    with pytest.raises(GaitError) as info:
        GaitTrajectory.from_csv(path)
    message = str(info.value)
    assert str(path) in message
    for pattern in expected:
        assert re.search(pattern, message), message
    assert isinstance(info.value, ParameterError)


def test_bad_options_are_refused_by_name(tmp_path):
    """Unknown units, sides, a non-positive cycle or cut-off raise ParameterError naming the option."""
    path = write_csv(tmp_path / "g.csv", ["t", *LEFT_JOINTS], _good_rows())
    for kwargs, field in [
        ({"units": "grad"}, "units"),
        ({"side": "middle"}, "side"),
        ({"cycle_duration": -1.0}, "cycle_duration"),
        ({"butterworth": True, "cutoff_hz": 0.0}, "cutoff_hz"),
    ]:
        with pytest.raises(ParameterError) as info:
            GaitTrajectory.from_csv(path, **kwargs)
        assert info.value.field == field
    with pytest.raises(ParameterError, match="side"):
        PAPER.desired(0.0, "middle")
    with pytest.raises(ParameterError, match="cycle_duration"):
        GaitTrajectory.paper(0.0)


def test_butterworth_barely_changes_paper_gait_but_removes_10hz_wiggle(tmp_path):
    """The 1.5 Hz zero-lag filter moves the smooth paper gait < 1° yet cuts a 10 Hz wiggle to < 5 %."""
    filtered = GaitTrajectory.paper(butterworth=True)
    assert filtered.cutoff_hz == 1.5 and "butterworth 1.5 Hz" in filtered.description
    t = np.linspace(0, 10, 2001)
    for side in SIDES:
        assert max_deg(filtered.desired(t, side)[0] - PAPER.desired(t, side)[0]) < 1.0
    amplitude = np.radians(2.0)
    clean = GaitTrajectory.from_csv(paper_csv(tmp_path / "c.csv", 1000), butterworth=True)
    noisy_path = paper_csv(tmp_path / "n.csv", 1000, wiggle=amplitude)
    raw = GaitTrajectory.from_csv(noisy_path)
    noisy = GaitTrajectory.from_csv(noisy_path, butterworth=True)
    tt = np.linspace(0, 10, 4001)
    moving = [JOINTS.index(j) for j in LEFT_JOINTS]
    for side in SIDES:
        raw_wiggle = np.abs(raw.desired(tt, side)[0] - PAPER.desired(tt, side)[0])[:, moving]
        assert raw_wiggle.max() > 0.9 * amplitude  # the wiggle is really in the data
        left = np.abs(noisy.desired(tt, side)[0] - clean.desired(tt, side)[0])
        assert left.max() < 0.05 * amplitude
        assert max_deg(noisy.desired(tt, side)[0] - PAPER.desired(tt, side)[0]) < 1.0


def test_sample_and_atomic_to_csv_round_trip(tmp_path):
    """sample() gives the grid 0…duration; to_csv writes t and {side}.{joint}.q/.v/.a and leaves no temp file."""
    t, table = PAPER.sample(0.01, 1.0)
    assert t.shape == (101,) and t[-1] == pytest.approx(1.0)
    assert table["right"][0].shape == (101, 5)
    out = PAPER.to_csv(tmp_path / "desired.csv", t)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["desired.csv"]
    data = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert data.dtype.names[:4] == (
        "t",
        "right.hip_frontal.q",
        "right.hip_frontal.v",
        "right.hip_frontal.a",
    )
    assert len(data.dtype.names) == 1 + 2 * 5 * 3
    for side in SIDES:
        for k, quantity in enumerate("qva"):
            for j, joint in enumerate(JOINTS):
                np.testing.assert_allclose(
                    data[f"{side}.{joint}.{quantity}"], table[side][k][:, j], rtol=1e-10, atol=1e-12
                )


def test_paper_gait_matches_the_authors_desired_table():
    """The Fourier gait reproduces PLLE-Sim's desired angles over 0…60 s within 0.02° on both legs."""
    if not REFERENCE_TABLE.is_file():
        pytest.skip(f"{REFERENCE_TABLE} (the authors' PLLE-Sim numbers) is not available")
    data = np.genfromtxt(REFERENCE_TABLE, delimiter=",", names=True)
    names = {
        "hip_frontal": "HipFron",
        "hip_transverse": "HipTrans",
        "hip_sagittal": "HipSag",
        "knee": "Knee",
        "ankle": "Ankle",
    }
    t = data["t_s"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(60.0)
    for side, prefix in (("left", "L"), ("right", "R")):
        q = PAPER.desired(t, side)[0]
        for j, joint in enumerate(JOINTS):
            ref = data[f"{prefix}_{names[joint]}_pos_rad"]
            assert max_deg(q[:, j] - ref) < 0.02, (side, joint)


def test_from_samples_equals_from_csv_and_names_bad_rows():
    """In-memory samples give the same gait as the CSV path, and a bad time row is named by number."""
    t = np.arange(40) * 0.25
    q = PAPER.desired(t, "left")[0]
    gait = GaitTrajectory.from_samples(t, q)
    tt = np.linspace(0, 10, 301)
    assert gait.period == pytest.approx(10.0)
    assert max_deg(gait.desired(tt, "right")[0] - PAPER.desired(tt, "right")[0]) < 0.05
    t_bad = t.copy()
    t_bad[9] = t_bad[8]
    with pytest.raises(GaitError, match=r"samples, row 10, column 't': time is not increasing"):
        GaitTrajectory.from_samples(t_bad, q)
    with pytest.raises(ParameterError, match=r"shape"):
        GaitTrajectory.from_samples(t, q[:, :4])
