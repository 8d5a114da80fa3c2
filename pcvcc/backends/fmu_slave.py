"""The controller FMU driven through fmpy by variable name, FMI 2.0 (FMU2Slave) or FMI 3.0
(FMU3Slave): one small interface for the co-simulation backend and the tests, so that the master
loop is written once for both versions. FMI 2.0 has scalars (`q[3]`), FMI 3.0 arrays (`q`);
Enumerations are Integers in FMI 2.0 and Int64 in FMI 3.0."""

from __future__ import annotations

import shutil
import tempfile
from ctypes import byref
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from pcvcc.errors import PcvccError

Logger = Callable[[int, str, str], None]   # (status, category, message)


class FmuSlave:
    """One instance of the FMU at `path`, instantiated, in its initialization mode after `start`.

    Attributes:
        fmi: 2 or 3.
        guid: the FMU's GUID (instantiation token).
        model_identifier: its modelIdentifier.
        ended: True once the FMU ended the run (on_fault = end: fmi2Discard with fmi2Terminated,
            or FMI 3.0 terminateSimulation).
        last_status: the status of the last doStep (0 OK, 1 warning, 2 discard).
    """

    def __init__(self, path: Path | str, *, logger: Logger | None = None, logging_on: bool = False,
                 early_return: bool = False, instance: str = "pcvcc"):
        from fmpy import extract, read_model_description

        md = read_model_description(str(path))
        self.fmi = int(md.fmiVersion[0])
        self.guid, self.model_identifier = md.guid, md.coSimulation.modelIdentifier
        self.variables = {v.name: v for v in md.modelVariables}
        self.ended, self.last_status, self.reached = False, 0, None
        self._unzipdir = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="pcvcc-fmu-"))
        self._logger = logger or (lambda status, category, message: None)
        try:
            self._instantiate(logging_on, early_return, instance)
        except BaseException:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            raise

    # -- creation ---------------------------------------------------------------------------

    def _instantiate(self, logging_on: bool, early_return: bool, instance: str) -> None:
        kw = dict(guid=self.guid, unzipDirectory=self._unzipdir, modelIdentifier=self.model_identifier,
                  instanceName=instance)
        if self.fmi == 2:
            from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

            self._slave = FMU2Slave(**kw)
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = fmi2CallbackLoggerTYPE(self._log2)
            callbacks.allocateMemory = defaultCallbacks.allocateMemory
            callbacks.freeMemory = defaultCallbacks.freeMemory
            self._callbacks = callbacks   # kept alive as long as the instance
            instantiate = lambda: self._slave.instantiate(callbacks=callbacks, loggingOn=logging_on)  # noqa: E731
        else:
            from fmpy.fmi3 import FMU3Slave

            self._slave = FMU3Slave(**kw)
            instantiate = lambda: self._slave.instantiate(  # noqa: E731
                loggingOn=logging_on, earlyReturnAllowed=early_return, logMessage=self._log3)
        try:
            instantiate()
        except Exception as exc:  # fmpy raises a plain Exception when instantiation returns NULL
            raise PcvccError(f"cannot instantiate the FMU: {exc}") from exc

    def _log2(self, env, instance, status, category, message) -> None:
        self._logger(int(status), (category or b"").decode(errors="replace"), (message or b"").decode(errors="replace"))

    def _log3(self, env, status, category, message) -> None:
        self._logger(int(status), (category or b"").decode(errors="replace"), (message or b"").decode(errors="replace"))

    # -- variables ----------------------------------------------------------------------------

    def _refs(self, name: str, n: int) -> list[int]:
        """The value references of the vector or scalar `name` of n entries (FMI 3.0: one array)."""
        if self.fmi == 3 or n == 1 and name in self.variables:
            return [self.variables[name].valueReference]
        return [self.variables[f"{name}[{i + 1}]"].valueReference for i in range(n)]

    def _type(self, name: str) -> str:
        key = name if name in self.variables else f"{name}[1]"
        return self.variables[key].type

    def set(self, name: str, values: Sequence[float] | float | int) -> None:
        """Set the variable (or vector) `name`."""
        vals = list(np.atleast_1d(values).tolist())
        vr = self._refs(name, len(vals))
        kind = self._type(name)
        s = self._slave
        if kind in ("Real", "Float64"):
            (s.setReal if self.fmi == 2 else s.setFloat64)(vr, [float(v) for v in vals])
        elif kind == "Enumeration" and self.fmi == 3:
            s.setInt64(vr, [int(v) for v in vals])
        else:
            (s.setInteger if self.fmi == 2 else s.setInt32)(vr, [int(v) for v in vals])

    def get(self, name: str, n: int = 1) -> np.ndarray:
        """The values of the variable (or vector of n entries) `name`."""
        vr = self._refs(name, n)
        kind = self._type(name)
        s = self._slave
        if kind in ("Real", "Float64"):
            out = s.getReal(vr) if self.fmi == 2 else s.getFloat64(vr, n)
        elif kind == "Enumeration" and self.fmi == 3:
            out = s.getInt64(vr, n)
        else:
            out = s.getInteger(vr) if self.fmi == 2 else s.getInt32(vr, n)
        return np.asarray(out, dtype=float)

    def set_debug_logging(self, on: bool, categories: Sequence[str] = ()) -> None:
        """fmi2SetDebugLogging / fmi3SetDebugLogging."""
        self._slave.setDebugLogging(on, list(categories))

    # -- life cycle ---------------------------------------------------------------------------

    def start(self, start_time: float = 0.0, settings: dict[str, Any] | None = None) -> None:
        """Enter initialization at `start_time`, set `settings` (name -> value(s)), exit it."""
        if self.fmi == 2:
            self._slave.setupExperiment(startTime=start_time)
            self._slave.enterInitializationMode()
        else:
            self._slave.enterInitializationMode(startTime=start_time)
        for name, value in (settings or {}).items():
            self.set(name, value)
        self._slave.exitInitializationMode()

    def do_step(self, t: float, step: float) -> int:
        """One communication step; returns its status (0 OK, 1 warning, 2 discard: the run ended).

        Raises:
            FMICallException: the FMU returned an error.
        """
        from fmpy.fmi1 import FMICallException

        if self.fmi == 2:
            from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

            try:
                status = self._slave.fmi2DoStep(self._slave.component, t, step, 1)
            except FMICallException as exc:
                if exc.status != 2:
                    raise
                status = 2
                self.ended = bool(self._slave.getBooleanStatus(fmi2Terminated))
                self.reached = self._slave.getRealStatus(fmi2LastSuccessfulTime)
        else:
            from fmpy.fmi3 import fmi3Boolean, fmi3Float64

            # called directly, not through FMU3Slave.doStep, which drops a warning status
            event, terminate, early, reached = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()
            status = self._slave.fmi3DoStep(self._slave.component, t, step, fmi3Boolean(True), byref(event),
                                            byref(terminate), byref(early), byref(reached))
            self.ended, self.reached = bool(terminate.value), reached.value
        self.last_status = int(status)
        return self.last_status

    def terminate(self) -> None:
        self._slave.terminate()

    def close(self) -> None:
        try:
            self._slave.freeInstance()
        finally:
            shutil.rmtree(self._unzipdir, ignore_errors=True)

    def __enter__(self) -> "FmuSlave":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
