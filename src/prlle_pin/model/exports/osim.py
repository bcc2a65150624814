"""OpenSim ``.osim`` of any kind: bodies, pin joints in the URDF's frames, weld-constraint braces.

Each moving body of the URDF becomes an OpenSim ``Body`` (mass, centre of mass and inertia about
it, in the joint's frame) on a ``PinJoint`` whose parent frame is the URDF joint frame (OpenSim
pin joints turn about their frames' common z axis, as the URDF's axis ``0 0 1`` does). OpenSim
writes orientations as body-fixed X–Y–Z angles; the URDF's ``rpy`` are fixed-axis X–Y–Z, so every
orientation is converted through its rotation matrix (`tree.body_xyz_angles`). Each joint's one
coordinate carries the URDF joint name. Gravity is along world (ground) −z.

Massless bodies: OpenSim (Simbody's tree builder) refuses a massless body whose child is massless
too ("a terminal massless body"), which the child's two hip links are. Such a child gets
`tree.PLACEHOLDER_MASS` at its joint origin and `tree.PLACEHOLDER_INERTIA`; the first of the pair
stays massless. The placeholder changes the mass matrix and gravity by about 1e-10 of their
largest entries (measured at most 1.1e-10, plle-sim child).

The coupled model's braces are ``WeldConstraint``s between the child's and the exoskeleton's brace
frames. OpenSim's ``InverseDynamicsSolver`` ignores constraints, so it solves the coupled model as
its two trees.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from ..._io import write_file
from ...errors import ModelError
from ..parameters import ModelParameters
from .tree import PLACEHOLDER_INERTIA, PLACEHOLDER_MASS, ModelTree, body_xyz_angles, model_tree


def require_opensim():
    """Import ``opensim`` or raise `MissingDependencyError` naming the ``export`` extra."""
    try:
        import opensim
    except ImportError as exc:
        from ...errors import MissingDependencyError

        raise MissingDependencyError("opensim", "export", "OpenSim .osim export") from exc
    return opensim


def placeholder_bodies(tree: ModelTree) -> set[str]:
    """Massless bodies whose parent is massless and not itself given a placeholder."""
    given: set[str] = set()
    for body in tree.bodies:
        if body.massless and body.parent is not None:
            parent = tree.body(body.parent)
            if parent.massless and parent.name not in given:
                given.add(body.name)
    return given


def opensim_model(tree: ModelTree):
    """The ``opensim.Model`` of a `ModelTree`, connections finalised (not yet initialised).

    Raises:
        MissingDependencyError: OpenSim is not installed.
    """
    osim = require_opensim()

    def vec(values) -> object:
        return osim.Vec3(*(float(v) for v in values))

    model = osim.Model()
    model.setName(tree.name)
    model.setGravity(vec([0.0, 0.0, -tree.gravity]))
    placeholders = placeholder_bodies(tree)
    bodies = {}
    for b in tree.bodies:
        if b.name in placeholders:
            mass, com = PLACEHOLDER_MASS, np.zeros(3)
            inertia = osim.Inertia(PLACEHOLDER_INERTIA, PLACEHOLDER_INERTIA, PLACEHOLDER_INERTIA)
        elif b.massless:
            mass, com, inertia = 0.0, np.zeros(3), osim.Inertia(0.0, 0.0, 0.0)
        else:
            t = b.inertia
            mass, com = b.mass, b.com
            inertia = osim.Inertia(t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2])
        body = osim.Body(b.name, float(mass), vec(com), inertia)
        model.addBody(body)
        bodies[b.name] = body
        parent = model.getGround() if b.parent is None else bodies[b.parent]
        joint = osim.PinJoint(
            b.joint,
            parent,
            vec(b.placement.translation),
            vec(body_xyz_angles(b.placement.rotation)),
            body,
            vec([0.0, 0.0, 0.0]),
            vec([0.0, 0.0, 0.0]),
        )
        coordinate = joint.upd_coordinates(0)
        coordinate.setName(b.joint)
        coordinate.setRangeMin(float(b.lower))
        coordinate.setRangeMax(float(b.upper))
        coordinate.setDefaultClamped(False)
        model.addJoint(joint)
    for brace in tree.braces:
        model.addConstraint(
            osim.WeldConstraint(
                brace.name,
                bodies[brace.child_body],
                vec(brace.child_placement.translation),
                vec(body_xyz_angles(brace.child_placement.rotation)),
                bodies[brace.exo_body],
                vec(brace.exo_placement.translation),
                vec(body_xyz_angles(brace.exo_placement.rotation)),
            )
        )
    model.finalizeConnections()
    return model


def osim_xml(tree: ModelTree) -> str:
    """The ``.osim`` document of a `ModelTree`, as OpenSim itself serialises it."""
    model = opensim_model(tree)
    with tempfile.TemporaryDirectory(prefix="prlle-osim-") as folder:
        path = Path(folder) / "model.osim"
        if not model.printToXML(str(path)):
            raise ModelError(f"OpenSim could not serialise {tree.name}")
        return path.read_text(encoding="utf-8")


def write_osim(params: ModelParameters, path: str | os.PathLike, kind: str = "coupled") -> Path:
    """Write the OpenSim model of ``kind`` to ``path`` atomically.

    Args:
        params: Parameter set.
        path: Output file (``.osim``).
        kind: ``"exoskeleton"``, ``"child"``, ``"coupled"`` (with weld braces) or ``"lumped"``.

    Returns:
        The path written.

    Raises:
        MissingDependencyError: OpenSim is not installed (``pip install prlle-pin[export]``).
    """
    return write_file(path, osim_xml(model_tree(params, kind)))
