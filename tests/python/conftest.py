"""Shared fixtures of the Python tests (run by tools/test after the FMUs are packed).

fmu_dir       target/fmu       (product FMUs: TrainLTD.fmu, WagonGroup.fmu)
fmu_test_dir  target/fmu-test  (test FMUs: Stepper.fmu)
railcosim     target/release/railcosim (the master binary)
FMU_DIR / FMU_TEST_DIR / RAILCOSIM override them; CARGO_TARGET_DIR moves target/.
"""
import os
import pathlib
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
if not TARGET.is_absolute():
    TARGET = ROOT / TARGET


def _path(env, default):
    return pathlib.Path(os.environ.get(env, default))


@pytest.fixture(scope="session")
def fmu_dir():
    return _path("FMU_DIR", TARGET / "fmu")


@pytest.fixture(scope="session")
def fmu_test_dir():
    return _path("FMU_TEST_DIR", TARGET / "fmu-test")


@pytest.fixture(scope="session")
def railcosim():
    return _path("RAILCOSIM", TARGET / "release" / "railcosim")


class LogCapture:
    """fmi2CallbackFunctions whose logger records (status, category, message).

    Our FMUs always call the logger with the format "%s" and the message as its one vararg. On
    x86-64 a variadic call passes that pointer where a sixth fixed argument would be, so a
    six-argument callback receives it unformatted: what we record is exactly what a C importer
    would print, and any other format is recorded as such (the tests then fail on it). fmpy's own
    C proxy (addLoggerProxy) is not used: it keeps the Python logger in a process-wide global,
    which would outlive this object and crash later tests."""

    def __init__(self):
        from ctypes import CFUNCTYPE, c_char_p, c_int, c_void_p, cast

        from fmpy.fmi2 import (
            calloc,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
            free,
        )

        self.messages = []
        self.formats = set()

        def log(env, name, status, category, fmt, arg):
            self.formats.add(fmt)
            message = arg.decode() if fmt == b"%s" and arg is not None else f"<format {fmt!r}>"
            self.messages.append((status, category.decode(), message))

        self._log = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p, c_char_p)(log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = cast(self._log, fmi2CallbackLoggerTYPE)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    def text(self):
        assert self.formats <= {b"%s"}, f"logger called with formats {self.formats}"
        return "\n".join(m for _, _, m in self.messages)


@pytest.fixture(scope="session")
def coupling_runs(railcosim, fmu_dir, tmp_path_factory):
    """The strategy runs of coupling_runs.py (some 5 min on 2 cores), shared by
    test_coupling.py and test_autostep.py."""
    import coupling_runs

    return coupling_runs.run_all(railcosim, fmu_dir, tmp_path_factory.mktemp("coupling"))


@pytest.fixture
def log_capture():
    return LogCapture()


def packed_fmus():
    """Every packed FMU (product and test), for parametrized tests; collected at import time."""
    dirs = [
        _path("FMU_DIR", TARGET / "fmu"),
        _path("FMU_TEST_DIR", TARGET / "fmu-test"),
    ]
    return sorted(p for d in dirs if d.is_dir() for p in d.glob("*.fmu"))
