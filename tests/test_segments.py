"""The anthropometric table choice and the foot with a heel (child segment and device plate)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from prlle_pin import Subject, parameter_set
from prlle_pin.app.cli import main
from prlle_pin.errors import ParameterError
from prlle_pin.model.anthropometry import SEGMENT_TABLES
from prlle_pin.model.urdf import description

BOY = Subject.preset("boy10")


def test_default_table_is_jensen_and_unknown_tables_are_refused():
    """Presets use Jensen's table; an unknown table name raises ParameterError naming the field."""
    assert BOY.segments == "jensen"
    with pytest.raises(ParameterError, match="segments"):
        dataclasses.replace(BOY, segments="winter")


def test_tables_give_their_own_mass_fractions():
    """de Leva's adult foot is 1.37 % of body mass, Dempster's 1.45 %, Jensen's (10 y) about 2 %."""
    fractions = {
        t: dataclasses.replace(BOY, segments=t).mass_fraction("foot") for t in SEGMENT_TABLES
    }
    assert fractions["deleva"] == pytest.approx(0.0137)
    assert fractions["dempster"] == pytest.approx(0.0145)
    assert 0.019 < fractions["jensen"] < 0.021


def test_foot_reaches_behind_the_ankle_and_its_com_sits_on_the_tables_endpoints():
    """The foot starts at the heel behind the ankle; de Leva's CoM is 44 % heel-to-toe, Dempster's mid malleolus-to-MT2."""
    heel = BOY.heel_to_ankle
    assert 0.15 * BOY.foot_length < heel < 0.25 * BOY.foot_length
    foot = BOY.segment("foot")
    assert foot.start == pytest.approx(-heel)
    assert foot.com_from_joint == pytest.approx(-heel + 0.4415 * BOY.foot_length)
    dempster = dataclasses.replace(BOY, segments="dempster").segment("foot")
    mt2 = BOY.foot_landmark("mt2_head") - heel
    assert dempster.com_from_joint == pytest.approx(0.5 * mt2)
    # the heel pulls the CoM back by the heel length compared with a foot laid out from the ankle
    assert foot.com_from_joint == pytest.approx(0.4415 * BOY.foot_length - heel)


def test_parameter_set_places_the_child_foot_com_and_the_plate_midpoint():
    """In D–H frame 5 (a5 ahead of the ankle) the child's foot CoM and the plate's lie where the geometry says."""
    params = parameter_set(BOY)
    a5 = params.leg("right").lengths[4]
    child = params.leg("right").child[4]
    exo = params.leg("right").exo[4]
    assert child.com[0] == pytest.approx(-a5 + BOY.segment("foot").com_from_joint)
    assert exo.com[0] == pytest.approx(-a5 + (a5 - BOY.heel_to_ankle) / 2.0)
    lumped = params.leg("right").lumped[4]
    assert lumped.mass == pytest.approx(child.mass + exo.mass)


def test_urdf_foot_visual_spans_heel_to_toe():
    """The child's foot box in the URDF is as long as the foot and starts at the heel."""
    entry = description(parameter_set(BOY), "child")["trees"][0]["links"][4]
    box = entry["visuals"][0]
    assert box["size"][0] == pytest.approx(BOY.foot_length)
    assert box["xyz"][0] - box["size"][0] / 2 == pytest.approx(-BOY.heel_to_ankle)


def test_tables_change_the_dynamics_but_not_the_geometry():
    """Different tables give different gravity torques at the same pose and the same link lengths."""
    from prlle_pin import LumpedLeg

    q = np.array([0.0, 0.0, 0.4, -0.3, 0.2])
    torques = {}
    for t in SEGMENT_TABLES:
        params = parameter_set(dataclasses.replace(BOY, segments=t))
        assert params.leg("right").lengths == parameter_set(BOY).leg("right").lengths
        torques[t] = LumpedLeg(params, "right").gravity(q)
    assert not np.allclose(torques["jensen"], torques["deleva"])
    assert not np.allclose(torques["jensen"], torques["dempster"])


def test_cli_segments_option(capsys):
    """``--segments dempster`` reaches the child; with a published set it exits 2 naming the field."""
    assert main(["info", "--subject", "boy10", "--segments", "dempster", "--json"]) == 0
    out = capsys.readouterr().out
    assert "dempster" in out
    assert main(["info", "--params", "paper", "--segments", "deleva"]) == 2
    assert "segments" in capsys.readouterr().err
