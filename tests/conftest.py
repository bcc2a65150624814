"""Shared fixtures: parameter sets, ../shared/reference, one quick reproduction, a state guard."""

from __future__ import annotations

import os
import signal
import warnings
from pathlib import Path

import pytest

from prlle_pin import parameter_set

REPO = Path(__file__).resolve().parents[1]
ALL_SETS = ("paper", "plle-sim", "girl8", "boy10", "boy12")


# A shell without job control starts background jobs with SIGINT ignored, and Python then never
# raises KeyboardInterrupt (nor do the `prlle` processes the tests start, which inherit it): the
# Ctrl-C tests would see a run finish instead of stop. Take Ctrl-C back as an interactive shell
# gives it.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


def reference_dir() -> Path | None:
    """The authors' reference numbers beside the checkout, if present."""
    candidates = [os.environ.get("PRLLE_REFERENCE"), REPO.parent / "shared" / "reference"]
    for c in candidates:
        if c and (Path(c) / "plle_sim_right_samples.csv").is_file():
            return Path(c)
    return None


@pytest.fixture(scope="session")
def reference() -> Path:
    path = reference_dir()
    if path is None:
        pytest.skip("../shared/reference (the authors' PLLE-Sim numbers) is not available")
    return path


_CACHE: dict = {}


def params_for(name: str):
    if name not in _CACHE:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _CACHE[name] = parameter_set(name)
    return _CACHE[name]


@pytest.fixture(params=ALL_SETS, scope="session")
def any_params(request):
    return params_for(request.param)


@pytest.fixture(scope="session")
def quick_reproduction(tmp_path_factory):
    """One quick reproduction (about 20 s) and its outcome, shared by the slow tests that read it
    (test_reproduce.py) or rerun into a copy of it (test_failures.py)."""
    from prlle_pin.studies.reproduce import Settings, reproduce

    out = tmp_path_factory.mktemp("reproduction")
    return out, reproduce(out, Settings(quick=True))


@pytest.fixture(autouse=True)
def _no_leaked_process_state():
    """Fail a test that leaves the SIGINT/SIGTERM handlers or the working directory changed.

    Many tests call the CLI's ``main`` in this process; it installs a SIGTERM handler for the
    length of a command, and a command that forgot to restore it (or moved the working
    directory) would change every later test. Warning filters are restored by pytest itself.
    """
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    cwd = os.getcwd()
    yield
    leaked = [sig.name for sig, h in handlers.items() if signal.getsignal(sig) is not h]
    for sig, handler in handlers.items():
        signal.signal(sig, handler)
    moved = os.getcwd() != cwd
    os.chdir(cwd)
    assert not leaked, f"the test left the handler of {', '.join(leaked)} changed"
    assert not moved, "the test left the working directory changed"
