"""The six cuffs' wrenches of one evaluation, as the plant's generalised force.

The same model as `sim.cuffs.cuff_wrenches` (its docstring has the formulas), evaluated for
the implicit step's inner loop, a few thousand times a run, by one compiled call
(`sim.cuff_kernel.cuff_step`: the kinematics of both trees, the twelve brace frames and the
springs, about 5 µs against 43 µs for the same in Pinocchio's SE3 algebra cuff by cuff and
numpy). What only the log needs (the child's wrench, deflection, dissipated power) is read
from the last evaluation's `state` (`compliant.CompliantCoupledPlant.cuff_log`).
`tests/test_cuffs.py` checks both forms agree, `tests/test_cuff_kernel.py` the kernel's
kinematics against Pinocchio.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..naming import BRACE_NAMES, SIDES
from .cuff_kernel import KinematicTables, cuff_step
from .cuffs import FOOT_ROWS, SOLE_AXIS, SOLE_SIGNS, STRAP_AXIS


class CuffLoop:
    """Evaluate every cuff of a compliant plant as a generalised force.

    Args:
        model: The coupled model (revolute joints, `cuff_kernel.KinematicTables`).
        frames: (child frame id, device frame id) per cuff.
        stiffness: (n, 6) diagonal of K per cuff [N/m, N·m/rad].
        damping: (n, 6) diagonal of D [N·s/m, N·m·s/rad].
    """

    def __init__(self, model: pin.Model, frames, stiffness, damping) -> None:
        self.cuffs = [(c, e) for c, e in frames]
        n = len(self.cuffs)
        ids = [f for pair in self.cuffs for f in pair]
        tables = KinematicTables(model, ids)
        self._joints, self._frames = tables.joints(), tables.frames()
        self._springs = np.array([stiffness, damping], dtype=float)
        # the soles press only (six cuffs of a plant, as `cuffs.cuff_wrenches`)
        self.unilateral = n == len(SIDES) * len(BRACE_NAMES)
        rows = zip(FOOT_ROWS, SOLE_SIGNS, strict=True) if self.unilateral else ()
        self._soles = np.array(
            [[row, sign, SOLE_AXIS, STRAP_AXIS] for row, sign in rows], dtype=float
        ).reshape(-1, 4)
        self._tau = np.zeros(model.nv)
        self._out_state = np.zeros((4, n, 6))
        self._pressing = np.ones(len(self._soles), dtype=np.int64)
        self._ready = False
        #: Whether each foot pressed on its sole at the last evaluation (right, left).
        self.pressing = (True,) * len(SIDES)
        self._code = -1

    def update(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The cuffs' generalised force Σ Jᵀ w [N·m] at (q [rad], q̇ [rad/s]).

        The returned array is overwritten by the next call.
        """
        code = cuff_step(
            q, v, self._joints, self._frames, self._springs, self._soles,
            self._tau, self._out_state, self._pressing,
        )  # fmt: skip
        self.absorb(code)
        return self._tau

    def kernel_arguments(self) -> tuple:
        """`cuff_step`'s frames, springs, soles and outputs, for a caller that runs it itself.

        `loop_kernel.loop_terms` does, then hands its result to `absorb`.
        """
        return self._frames, self._springs, self._soles, self._out_state, self._pressing

    def absorb(self, code: int) -> None:
        """Take in an evaluation `cuff_step` made into this loop's outputs (its contact bits)."""
        if code != self._code and self.unilateral:
            self._code = code
            self.pressing = tuple(bool(p) for p in self._pressing)
        self._ready = True

    def tables(self) -> tuple:
        """The kernel's joint and frame tables (`cuff_kernel.KinematicTables`)."""
        return self._joints, self._frames

    def state(self) -> np.ndarray:
        """The last evaluation's cuff state (4, n, 6); a view the next evaluation overwrites.

        y = (p [m], φ [rad]), ẏ, the child's wrench in its brace frame (f [N], τ [N·m]) and the
        damping acting [N·s/m, N·m·s/rad].
        """
        return self._out_state

    def ready(self) -> bool:
        """Whether an evaluation has run."""
        return self._ready
