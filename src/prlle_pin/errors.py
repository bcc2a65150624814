"""The exceptions prlle-pin raises, each naming the field, the value and what is allowed."""

from __future__ import annotations


class PrlleError(Exception):
    """Base class of every error raised by prlle-pin.

    Picklable whatever a subclass's constructor takes, so an error raised in a worker process
    (a process pool, Dask) reaches the caller as itself, message and fields intact.
    """

    def __reduce__(self):
        return _rebuild, (type(self), self.args, self.__dict__.copy())


def _rebuild(cls: type, args: tuple, state: dict) -> PrlleError:
    """Recreate a pickled error without calling its constructor."""
    error = cls.__new__(cls)
    Exception.__init__(error, *args)
    error.__dict__.update(state)
    return error


class ParameterError(PrlleError, ValueError):
    """A parameter is missing, unknown or outside its allowed range."""

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is not allowed: expected {allowed}")


class DeviceFitError(ParameterError):
    """The exoskeleton cannot be adjusted to fit the child."""

    def __init__(self, quantity: str, value: float, low: float, high: float, unit: str) -> None:
        self.low = low
        self.high = high
        super().__init__(quantity, value, f"the device's range {low:g}–{high:g} {unit}")
        self.args = (
            f"the device does not fit this child: {quantity} {value:.4g} {unit} is outside the "
            f"device's range {low:g}–{high:g} {unit}",
        )


class InertiaError(PrlleError, ValueError):
    """A link's mass properties do not describe a physical rigid body."""

    def __init__(self, link: str, reason: str) -> None:
        self.link = link
        self.reason = reason
        super().__init__(f"link {link!r} is not a physical rigid body: {reason}")


class ModelError(PrlleError):
    """A generated model failed to load or validate."""


class MissingDependencyError(PrlleError, ImportError):
    """An optional package a feature needs is not installed; the message says how to add it."""

    def __init__(self, package: str, extra: str, purpose: str) -> None:
        self.package = package
        self.extra = extra
        self.purpose = purpose
        super().__init__(
            f"{purpose} needs the optional package {package!r}: pip install prlle-pin[{extra}]"
        )
