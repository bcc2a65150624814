"""biorbd ``.bioMod`` of any kind: one segment per joint, braces as six loop constraints each.

Every moving body of the URDF is a segment named after its URDF joint (biorbd names a degree of
freedom ``{segment}_RotZ``, so the joint ``right_exo_knee`` is the DoF ``right_exo_knee_RotZ``;
`dof_joint_names` strips the suffix). The segment's ``rt`` is the joint frame in its parent's
frame, written as a 4×4 matrix (``rtinmatrix 1``, no angle convention involved), and it turns about
its own z (``rotations z``), as the URDF joint does. Mass, centre of mass and the inertia about it
are in that frame; massless bodies get ``mass 0`` (RBDL accepts them). Gravity is along −z.

Each brace of the coupled model is written as six ``loopconstraint`` blocks (one per spatial axis
of the child's brace frame, rotations then translations) between the child's segment and the
exoskeleton's, placed with ``rtpredecessor``/``rtsuccessor`` (body-fixed X–Y–Z angles, then the
translation). A marker block names the origin and the axis tips of every brace frame, so the
welds can be checked on positions. biorbd's loop constraints act in its constrained forward
dynamics only (``ForwardDynamicsConstraintsDirect``); its inverse dynamics solves the trees.
"""

from __future__ import annotations

import locale
import os
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..._io import write_file
from ..parameters import ModelParameters
from .tree import ModelTree, body_xyz_angles, model_tree

#: Length [m] of the axis markers of each brace frame.
AXIS_MARKER = 0.1
DOF_SUFFIX = "_RotZ"


def require_biorbd():
    """Import ``biorbd`` or raise `MissingDependencyError` naming the ``export`` extra."""
    try:
        import biorbd
    except ImportError as exc:
        from ...errors import MissingDependencyError

        raise MissingDependencyError("biorbd", "export", "biorbd .bioMod export") from exc
    return biorbd


def load_biomod(path: str | os.PathLike):
    """``biorbd.Model(path)``, leaving the process's locale as it was.

    biorbd's reader sets the C locale for the whole process (Python then decodes subprocess
    output as ASCII); this restores the previous one.
    """
    biorbd = require_biorbd()
    saved = locale.setlocale(locale.LC_ALL)
    try:
        return biorbd.Model(str(path))
    finally:
        locale.setlocale(locale.LC_ALL, saved)


def dof_joint_names(names) -> list[str]:
    """The URDF joint names of biorbd DoF names (``right_exo_knee_RotZ`` → ``right_exo_knee``)."""
    out = []
    for name in names:
        text = name if isinstance(name, str) else name.to_string()
        out.append(text[: -len(DOF_SUFFIX)] if text.endswith(DOF_SUFFIX) else text)
    return out


def _f(value: float) -> str:
    return repr(float(value))


def _vec(values) -> str:
    return " ".join(_f(v) for v in values)


def brace_markers(placement: pin.SE3) -> list[tuple[str, np.ndarray]]:
    """Suffix and position (in the body frame) of a brace frame's origin and axis tips."""
    points = [("origin", placement.translation)]
    for k, axis in enumerate("xyz"):
        points.append((axis, placement.act(AXIS_MARKER * np.eye(3)[k])))
    return points


def biomod_text(tree: ModelTree) -> str:
    """The ``.bioMod`` document of a `ModelTree` (see the module docstring)."""
    segment_of = {b.name: b.joint for b in tree.bodies}
    lines = [
        "version 4",
        f"// {tree.name}: written by prlle_pin.exports.biomod from the {tree.kind} URDF.",
        "// Segments are named after the URDF joints; each DoF is {joint}_RotZ.",
        f"gravity 0 0 {_f(-tree.gravity)}",
        "",
    ]
    for b in tree.bodies:
        matrix = b.placement.homogeneous
        com = np.zeros(3) if b.massless else b.com
        inertia = np.zeros((3, 3)) if b.massless else b.inertia
        lines += [
            f"segment {b.joint}",
            f"    parent {segment_of[b.parent] if b.parent else 'base'}",
            "    rtinmatrix 1",
            "    rt",
            *(f"        {_vec(row)}" for row in matrix),
            "    rotations z",
            f"    rangesq {_f(b.lower)} {_f(b.upper)}",
            f"    mass {_f(max(b.mass, 0.0))}",
            f"    com {_vec(com)}",
            "    inertia",
            *(f"        {_vec(row)}" for row in inertia),
            "endsegment",
            "",
        ]
    for brace in tree.braces:
        for frame, body, placement in (
            (brace.child_frame, brace.child_body, brace.child_placement),
            (brace.exo_frame, brace.exo_body, brace.exo_placement),
        ):
            for suffix, point in brace_markers(placement):
                lines += [
                    f"marker {frame}_{suffix}",
                    f"    parent {segment_of[body]}",
                    f"    position {_vec(point)}",
                    "endmarker",
                ]
        lines.append("")
        child_rt = (body_xyz_angles(brace.child_placement.rotation), brace.child_placement)
        exo_rt = (body_xyz_angles(brace.exo_placement.rotation), brace.exo_placement)
        for k in range(6):
            axis = np.zeros(6)
            axis[k] = 1.0
            lines += [
                f"// {brace.name}, axis {k + 1} of 6 (rx ry rz tx ty tz of the child's brace)",
                "loopconstraint",
                f"    predecessor {segment_of[brace.child_body]}",
                f"    successor {segment_of[brace.exo_body]}",
                f"    rtpredecessor {_vec(child_rt[0])} xyz {_vec(child_rt[1].translation)}",
                f"    rtsuccessor {_vec(exo_rt[0])} xyz {_vec(exo_rt[1].translation)}",
                f"    axis {_vec(axis)}",
                "    stabilizationparameter 0.1",
                "endloopconstraint",
            ]
        lines.append("")
    return "\n".join(lines) + "\n"


def write_biomod(params: ModelParameters, path: str | os.PathLike, kind: str = "coupled") -> Path:
    """Write the biorbd model of ``kind`` to ``path`` atomically.

    Writing needs no biorbd; reading the file back does (``pip install prlle-pin[export]``).

    Args:
        params: Parameter set.
        path: Output file (``.bioMod``).
        kind: ``"exoskeleton"``, ``"child"``, ``"coupled"`` (with loop-constraint braces) or
            ``"lumped"``.

    Returns:
        The path written.
    """
    return write_file(path, biomod_text(model_tree(params, kind)))
