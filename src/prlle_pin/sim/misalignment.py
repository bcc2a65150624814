"""Misalignment: the exoskeleton's joint axes displaced from the child's anatomical joint centres.

An offset δ [m] for joint i moves the child's joint axis i by −δ along the x axis of D–H frame
i−1 (perpendicular to the axis z_{i−1}), so the exoskeleton's axis sits δ away from the child's.
Everything the child's joint carries (its segment, the brace frames and the next joints) is moved
back by +δ, so at q = 0 the two legs coincide exactly and the braces are closed; as the joint
turns, the child's segment and the exoskeleton's link rotate about different axes and the braces
are strained. For the hip that is a lateral offset of the frontal axis, for the knee and the
ankle an offset along the thigh and the shank. Rigid welds lock a misaligned joint, so a
misaligned model needs compliant braces (`compliant.py`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from ..errors import ParameterError
from ..model.urdf import tree_prefix
from ..naming import JOINTS, SIDES

#: An offset larger than this [m] is not a misalignment but a different device.
MAX_OFFSET = 0.1


def parse_misalignment(text: str | Mapping[str, float] | None) -> dict[str, float]:
    """``"hip_frontal=0.02,knee=-0.01"`` (or a mapping) → {joint: offset [m]}, validated."""
    if text is None or text == "":
        return {}
    if isinstance(text, Mapping):
        items = list(text.items())
    else:
        items = []
        for part in str(text).split(","):
            name, sep, value = part.partition("=")
            if not sep:
                raise ParameterError("misalignment", part, "joint=offset pairs, e.g. knee=0.02")
            items.append((name.strip(), value.strip()))
    out: dict[str, float] = {}
    for name, value in items:
        if name in out:
            raise ParameterError("misalignment", text, f"each joint once ({name} is given twice)")
        if name not in JOINTS:
            raise ParameterError("misalignment joint", name, f"one of {', '.join(JOINTS)}")
        try:
            offset = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"misalignment {name}", value, "an offset in metres") from None
        if not abs(offset) <= MAX_OFFSET:
            raise ParameterError(f"misalignment {name}", value, f"|offset| ≤ {MAX_OFFSET} m")
        out[name] = offset
    return out


def misalign(model: pin.Model, offsets: Mapping[str, float], sides=SIDES) -> pin.Model:
    """A copy of the coupled ``model`` whose child joints are displaced by ``offsets`` [m].

    Args:
        model: The coupled Pinocchio model (child and exoskeleton trees).
        offsets: {joint name: δ [m]} (see `parse_misalignment`).
        sides: The legs to misalign.
    """
    model = pin.Model(model)
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    for side in sides:
        prefix = tree_prefix(side, "child")
        for joint, delta in offsets.items():
            if delta == 0.0:
                continue
            index = JOINTS.index(joint)
            jid = model.getJointId(prefix + joint)
            # x axis of D–H frame i−1, in the joint's own frame at q = 0
            x_world = data.oMf[model.getFrameId(f"{prefix}dh{index}")].rotation[:, 0]
            p = -delta * (data.oMi[jid].rotation.T @ x_world)
            model.jointPlacements[jid] = model.jointPlacements[jid] * pin.SE3(np.eye(3), p)
            back = pin.SE3(np.eye(3), -p)
            inertia = model.inertias[jid]
            model.inertias[jid] = pin.Inertia(inertia.mass, inertia.lever - p, inertia.inertia)
            for k in range(len(model.frames)):
                frame = model.frames[k]
                if frame.parentJoint == jid:
                    frame.placement = back * frame.placement
                    model.frames[k] = frame
            for child in range(1, model.njoints):
                if model.parents[child] == jid:
                    model.jointPlacements[child] = back * model.jointPlacements[child]
    return model
