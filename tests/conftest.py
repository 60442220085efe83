"""Shared test fixtures.

fmpy (0.3.x) formats an FMI 2 log message in a native proxy that calls the
*last* logger registered with ``fmpy.logging.addLoggerProxy``, for every FMU,
including those that use fmpy's default callbacks. A test that passes its own
``logger=`` to ``fmpy.simulate_fmu`` therefore leaves that proxy pointing at a
ctypes thunk that is freed when the run returns, and the next FMU that logs
through the default callbacks jumps into freed memory (a segfault, seen in a
full run). After every test the proxy is pointed back at a logger that lives as
long as the process.

Hypothesis draws new random examples on every run, except under the profile
``ci`` (``HYPOTHESIS_PROFILE=ci``, set by ``.ci/run``), which draws the same ones
each time: a property that fails in CI fails again when rerun.
"""

from __future__ import annotations

import os
from ctypes import byref

import pytest
from fmpy import fmi2
from fmpy.logging import addLoggerProxy
from hypothesis import settings

settings.register_profile("ci", derandomize=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

#: fmpy's default FMI 2 logger as a ctypes thunk, and callbacks holding it, kept alive for the session.
_LIVE_LOGGER = fmi2.fmi2CallbackLoggerTYPE(fmi2.printLogMessage)
_LIVE_CALLBACKS = fmi2.fmi2CallbackFunctions()


@pytest.fixture(autouse=True)
def _fmpy_logger_proxy_stays_valid():
    """Re-register a live logger with fmpy's native proxy after each test."""
    yield
    # the proxy stores callbacks.logger and puts itself there: hand it the thunk each time, never itself
    _LIVE_CALLBACKS.logger = _LIVE_LOGGER
    addLoggerProxy(byref(_LIVE_CALLBACKS))
