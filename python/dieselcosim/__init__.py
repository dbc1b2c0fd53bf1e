"""Co-simulation helpers for the DieselAirPath (and, later, AirPathFTC) FMUs, built on fmpy.

`Fmu` is a thin, name-based wrapper around `fmpy.fmi2.FMU2Slave` that routes the FMU's log
messages (formatted by fmpy's native logger proxy) into a Python list, so that tests can assert on
them. `plant_run` runs the plant open loop over a piecewise-constant input profile.
"""

from .fmu import Fmu, FmiError, plant_run, FMU_DIR

__all__ = ["Fmu", "FmiError", "plant_run", "FMU_DIR"]
