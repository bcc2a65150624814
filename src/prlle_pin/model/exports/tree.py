"""The rigid-body tree of a generated URDF, as every exporter writes it: bodies, joints, braces."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ...errors import ModelError, ParameterError
from ..parameters import ModelParameters
from ..urdf import KINDS, build_urdf, load_pinocchio, tree_prefix

#: Mass [kg] and principal moments [kg·m²] given to a massless moving body where a tool refuses
#: one (MuJoCo, OpenSim); of order 1e-12 of the legs' mass matrix and gravity torques.
PLACEHOLDER_MASS = 1e-9
PLACEHOLDER_INERTIA = 1e-12


@dataclass(frozen=True)
class Visual:
    """A primitive shape of the URDF, placed in its body's frame.

    Attributes:
        shape: ``"cylinder"`` (along z), ``"box"`` or ``"sphere"``.
        size: Radius and length [m] (cylinder), edge lengths [m] (box) or radius [m] (sphere).
        placement: The shape's frame in the body frame.
        material: The URDF material name.
    """

    shape: str
    size: tuple[float, ...]
    placement: pin.SE3
    material: str


@dataclass(frozen=True)
class Body:
    """One moving body: the URDF link after a revolute joint, in that joint's frame.

    Attributes:
        name: The URDF link name, e.g. ``right_exo_thigh``.
        joint: The URDF joint name, e.g. ``right_exo_hip_sagittal`` (rotation about its z axis).
        parent: The parent body's name, or None for the world (the fixed pelvis).
        placement: The joint frame in the parent body's frame (in the world for None).
        mass: [kg].
        com: Centre of mass in the body frame [m].
        inertia: Inertia about the centre of mass, body axes [kg·m²].
        lower: Lower joint limit [rad].
        upper: Upper joint limit [rad].
        visuals: The URDF's visual shapes of this body and its fixed frames.
    """

    name: str
    joint: str
    parent: str | None
    placement: pin.SE3
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    lower: float
    upper: float
    visuals: tuple[Visual, ...] = ()

    @property
    def massless(self) -> bool:
        """True if the URDF gives the body no mass."""
        return self.mass <= 0.0


@dataclass(frozen=True)
class Brace:
    """A brace of the coupled model: the child's brace frame welded to the exoskeleton's.

    Attributes:
        name: ``{side}_{thigh|shank|foot}_brace``.
        child_body: Body carrying the child's brace frame.
        child_placement: The child's brace frame in ``child_body``'s frame.
        exo_body: Body carrying the exoskeleton's brace frame.
        exo_placement: The exoskeleton's brace frame in ``exo_body``'s frame.
        child_frame: The URDF link name of the child's brace frame.
        exo_frame: The URDF link name of the exoskeleton's brace frame.
    """

    name: str
    child_body: str
    child_placement: pin.SE3
    exo_body: str
    exo_placement: pin.SE3
    child_frame: str
    exo_frame: str


@dataclass(frozen=True)
class ModelTree:
    """A model of one kind as a tree of bodies (parents first) plus brace welds.

    Attributes:
        name: Model name, e.g. ``prlle_boy10_coupled``.
        kind: One of `prlle_pin.urdf.KINDS`.
        bodies: The moving bodies, every parent before its children.
        braces: The welds (coupled model only).
        gravity: Magnitude of gravity along world −z [m/s²].
        urdf: The URDF the tree was read from.
    """

    name: str
    kind: str
    bodies: tuple[Body, ...]
    braces: tuple[Brace, ...]
    gravity: float
    urdf: str = field(repr=False)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """URDF joint names in body order."""
        return tuple(b.joint for b in self.bodies)

    def body(self, name: str) -> Body:
        """The body called ``name``."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise ModelError(f"no body {name!r} in {self.name}")


def _visuals(root: ET.Element, model: pin.Model, joint_id: int) -> tuple[Visual, ...]:
    """The visuals of every URDF link rigidly attached to joint ``joint_id``, in its frame."""
    out = []
    for link in root.findall("link"):
        name = link.get("name")
        if not model.existFrame(name, pin.FrameType.BODY):
            continue
        frame = model.frames[model.getFrameId(name, pin.FrameType.BODY)]
        if frame.parentJoint != joint_id:
            continue
        for visual in link.findall("visual"):
            origin = visual.find("origin")
            attrs = origin.attrib if origin is not None else {}
            xyz = np.array([float(x) for x in attrs.get("xyz", "0 0 0").split()])
            rpy = [float(x) for x in attrs.get("rpy", "0 0 0").split()]
            local = pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)
            geometry = visual.find("geometry")[0]
            if geometry.tag == "cylinder":
                size = (float(geometry.get("radius")), float(geometry.get("length")))
            elif geometry.tag == "box":
                size = tuple(float(x) for x in geometry.get("size").split())
            elif geometry.tag == "sphere":
                size = (float(geometry.get("radius")),)
            else:  # the generator writes only primitives
                continue
            material = visual.find("material")
            out.append(
                Visual(
                    geometry.tag,
                    size,
                    frame.placement * local,
                    material.get("name") if material is not None else "",
                )
            )
    return tuple(out)


def model_tree(params: ModelParameters, kind: str = "coupled") -> ModelTree:
    """Read the URDF of ``kind`` (`build_urdf`) into a `ModelTree`.

    Args:
        params: Parameter set.
        kind: ``"exoskeleton"``, ``"child"``, ``"coupled"`` or ``"lumped"``.

    Raises:
        ParameterError: Unknown kind.
    """
    if kind not in KINDS:
        raise ParameterError("kind", kind, f"one of {', '.join(KINDS)}")
    urdf = build_urdf(params, kind)
    model = load_pinocchio(urdf)
    root = ET.fromstring(urdf)
    children = {j.get("name"): j.find("child").get("link") for j in root.findall("joint")}
    limits = {
        j.get("name"): (float(j.find("limit").get("lower")), float(j.find("limit").get("upper")))
        for j in root.findall("joint")
        if j.get("type") == "revolute"
    }
    bodies = []
    for i in range(1, model.njoints):
        joint = model.names[i]
        inertia = model.inertias[i]
        parent = model.parents[i]
        lower, upper = limits[joint]
        bodies.append(
            Body(
                name=children[joint],
                joint=joint,
                parent=children[model.names[parent]] if parent > 0 else None,
                placement=pin.SE3(model.jointPlacements[i]),
                mass=float(inertia.mass),
                com=np.array(inertia.lever),
                inertia=np.array(inertia.inertia),
                lower=lower,
                upper=upper,
                visuals=_visuals(root, model, i),
            )
        )
    bodies = tuple(bodies)
    body_of_joint = {i: bodies[i - 1].name for i in range(1, model.njoints)}
    braces = []
    if kind == "coupled":
        from ..urdf import BRACE_FRAMES  # same order as the package's CoupledPlant

        for child_name, exo_name in BRACE_FRAMES:
            child = model.frames[model.getFrameId(child_name)]
            exo = model.frames[model.getFrameId(exo_name)]
            side = child_name.split("_")[0]
            braces.append(
                Brace(
                    name=side + "_" + child_name[len(tree_prefix(side, "child")) :],
                    child_body=body_of_joint[child.parentJoint],
                    child_placement=pin.SE3(child.placement),
                    exo_body=body_of_joint[exo.parentJoint],
                    exo_placement=pin.SE3(exo.placement),
                    child_frame=child_name,
                    exo_frame=exo_name,
                )
            )
    return ModelTree(
        name=root.get("name"),
        kind=kind,
        bodies=bodies,
        braces=tuple(braces),
        gravity=float(params.gravity),
        urdf=urdf,
    )


def body_xyz_angles(rotation: np.ndarray) -> np.ndarray:
    """Body-fixed X–Y–Z Euler angles (a, b, c) [rad] with R = Rx(a) Ry(b) Rz(c).

    OpenSim's and biorbd's orientation convention; URDF's ``rpy`` is R = Rz(y) Ry(p) Rx(r).
    """
    r = np.asarray(rotation, dtype=float)
    b = float(np.arcsin(np.clip(r[0, 2], -1.0, 1.0)))
    if abs(r[0, 2]) < 1.0 - 1e-12:
        a = float(np.arctan2(-r[1, 2], r[2, 2]))
        c = float(np.arctan2(-r[0, 1], r[0, 0]))
    else:  # gimbal lock: put the whole remaining rotation into a
        a = float(np.arctan2(r[2, 1], r[1, 1]))
        c = 0.0
    return np.array([a, b, c])


def body_xyz_matrix(angles: np.ndarray) -> np.ndarray:
    """R = Rx(a) Ry(b) Rz(c) of body-fixed X–Y–Z angles [rad] (inverse of `body_xyz_angles`)."""
    a, b, c = (float(x) for x in angles)
    return pin.utils.rotate("x", a) @ pin.utils.rotate("y", b) @ pin.utils.rotate("z", c)
