"""MuJoCo MJCF of any kind; the coupled model's braces as MuJoCo weld equality constraints.

Every moving body of the URDF becomes an MJCF body in its joint's frame with one hinge about z
(named as the URDF joint), its mass, centre of mass and full inertia about it. Massless bodies
(the child's hip links) get `tree.PLACEHOLDER_MASS` and `tree.PLACEHOLDER_INERTIA`, which MuJoCo
needs. Each brace is a site on the child's segment and one on the exoskeleton's, joined by a
``<weld site1 site2>``. MuJoCo's constraints are soft: a weld pulls its error back with a
reference acceleration set by ``solref`` (time constant, damping ratio) and ``solimp``
(impedance); `WELD_SOLREF`, `WELD_SOLIMP` and `TIMESTEP` below keep the error below 0.1 mm in the
passive scenario. Visuals are kept as non-colliding geoms; contacts are disabled.

Not expressible: the compliant braces of `prlle_pin.compliant` (a spring-damper in N/m and N·m/rad
on the SE(3) log of the pose error). A weld with negative ``solref`` takes a stiffness and damping,
but per unit of the constraint's effective mass (in acceleration units), not as a physical spring;
only the rigid braces are exported.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..._io import write_file
from ..parameters import ModelParameters
from .tree import PLACEHOLDER_INERTIA, PLACEHOLDER_MASS, Body, ModelTree, model_tree

#: Weld time constant [s] and damping ratio (MuJoCo ``solref``; the time constant must be at least
#: twice the step).
WELD_SOLREF = (0.002, 1.0)
#: Weld impedance (MuJoCo ``solimp``: d0, d_width, width [m], midpoint, power).
WELD_SOLIMP = (0.999, 0.9999, 0.001, 0.5, 2.0)
#: Integration step [s] and integrator written into the file.
TIMESTEP = 0.0005
INTEGRATOR = "RK4"
COLOURS = {
    "exoskeleton": "0.25 0.45 0.75 1",
    "child": "0.95 0.75 0.6 1",
    "lumped": "0.55 0.6 0.55 1",
}


def _num(values) -> str:
    return " ".join(repr(float(v)) for v in np.atleast_1d(values))


def _pose(element: ET.Element, placement: pin.SE3) -> None:
    """Set ``pos`` and ``quat`` (w x y z) of an MJCF element."""
    quat = pin.Quaternion(placement.rotation)
    element.set("pos", _num(placement.translation))
    element.set("quat", _num([quat.w, quat.x, quat.y, quat.z]))


def _body(parent: ET.Element, body: Body, sites: list[tuple[str, pin.SE3]]) -> ET.Element:
    element = ET.SubElement(parent, "body", name=body.name)
    _pose(element, body.placement)
    inertial = ET.SubElement(element, "inertial")
    if body.massless:
        inertial.set("pos", "0 0 0")
        inertial.set("mass", repr(PLACEHOLDER_MASS))
        inertial.set("diaginertia", _num([PLACEHOLDER_INERTIA] * 3))
    else:
        t = body.inertia
        inertial.set("pos", _num(body.com))
        inertial.set("mass", repr(body.mass))
        inertial.set("fullinertia", _num([t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2]]))
    ET.SubElement(
        element,
        "joint",
        name=body.joint,
        type="hinge",
        axis="0 0 1",
        limited="false",
        range=_num([body.lower, body.upper]),
    )
    for visual in body.visuals:
        geom = ET.SubElement(element, "geom", type=visual.shape, material=visual.material)
        if visual.shape == "cylinder":
            geom.set("size", _num([visual.size[0], visual.size[1] / 2.0]))
        elif visual.shape == "box":
            geom.set("size", _num(np.asarray(visual.size) / 2.0))
        else:
            geom.set("size", _num(visual.size))
        _pose(geom, visual.placement)
    for name, placement in sites:
        site = ET.SubElement(element, "site", name=name, size="0.01")
        _pose(site, placement)
    return element


def mjcf_xml(tree: ModelTree) -> str:
    """The MJCF document of a `ModelTree` (see the module docstring)."""
    root = ET.Element("mujoco", model=tree.name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    option = ET.SubElement(
        root,
        "option",
        gravity=_num([0.0, 0.0, -tree.gravity]),
        timestep=repr(TIMESTEP),
        integrator=INTEGRATOR,
    )
    ET.SubElement(option, "flag", contact="disable")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1", mass="0")
    ET.SubElement(
        default,
        "equality",
        solref=_num(WELD_SOLREF),
        solimp=_num(WELD_SOLIMP),
    )
    asset = ET.SubElement(root, "asset")
    for name, rgba in COLOURS.items():
        ET.SubElement(asset, "material", name=name, rgba=rgba)
    world = ET.SubElement(root, "worldbody")
    sites: dict[str, list[tuple[str, pin.SE3]]] = {b.name: [] for b in tree.bodies}
    for brace in tree.braces:
        sites[brace.child_body].append((brace.child_frame, brace.child_placement))
        sites[brace.exo_body].append((brace.exo_frame, brace.exo_placement))
    elements: dict[str | None, ET.Element] = {None: world}
    for body in tree.bodies:
        elements[body.name] = _body(elements[body.parent], body, sites[body.name])
    if tree.braces:
        equality = ET.SubElement(root, "equality")
        for brace in tree.braces:
            ET.SubElement(
                equality, "weld", name=brace.name, site1=brace.child_frame, site2=brace.exo_frame
            )
    ET.indent(root, space="  ")
    header = (
        f"<!-- {tree.name}: written by prlle_pin.exports.mjcf from the {tree.kind} URDF; "
        "hinge joints carry the URDF's joint names. -->\n"
    )
    return header + ET.tostring(root, encoding="unicode") + "\n"


def write_mjcf(params: ModelParameters, path: str | os.PathLike, kind: str = "coupled") -> Path:
    """Write the MJCF of ``kind`` to ``path`` atomically.

    Args:
        params: Parameter set.
        path: Output file (``.xml``).
        kind: ``"exoskeleton"``, ``"child"``, ``"coupled"`` (with weld braces) or ``"lumped"``.

    Returns:
        The path written.
    """
    return write_file(path, mjcf_xml(model_tree(params, kind)))
