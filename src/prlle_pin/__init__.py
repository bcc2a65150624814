"""prlle-pin: paediatric lower-limb exoskeleton design and evaluation by simulation."""

from .anthropometry import Subject
from .device import ACTUATED_JOINTS, JOINTS, SIDES, Device
from .errors import DeviceFitError, InertiaError, ModelError, ParameterError, PrlleError
from .model import LumpedLeg
from .parameters import ModelParameters, parameter_set
from .urdf import KINDS, build_urdf

__version__ = "0.1.0"

__all__ = [
    "ACTUATED_JOINTS",
    "JOINTS",
    "KINDS",
    "SIDES",
    "Device",
    "DeviceFitError",
    "InertiaError",
    "LumpedLeg",
    "ModelError",
    "ModelParameters",
    "ParameterError",
    "PrlleError",
    "Subject",
    "__version__",
    "build_urdf",
    "parameter_set",
]
