"""aspifmu: the asymmetric shifting Prandtl-Ishlinskii (ASPI) hysteresis model of
Li, Su and Chen (2014) as FMI 2.0 co-simulation FMUs, with identification,
compensation and closed-loop experiments in Python.

Every model equation is computed by the C core in fmu_src/sources/ (through the
Cython extension aspifmu._core), the same code the FMUs run. The series functions live in
:mod:`aspifmu.operators`, the fit in :mod:`aspifmu.fitting`.
"""
from ._deprecation import alias_module
from ._version import __version__ as __version__
from .fitting import IdentificationReport, identify
from .operators import (
    CompensationError,
    compensation_error,
    hysteresis,
    inverse_hysteresis,
    inverse_hysteresis_detail,
    pi_inverse,
    pi_operator,
    shift_part,
)
from .params import AspiParameters, paper_parameters, start_values

__all__ = [
    "AspiParameters", "paper_parameters", "start_values",
    "hysteresis", "inverse_hysteresis", "inverse_hysteresis_detail", "pi_inverse",
    "pi_operator", "shift_part", "compensation_error", "CompensationError",
    "identify", "IdentificationReport",
]

# Module names before 0.2.0: aspifmu.model (the series functions) and aspifmu.identify
# (the module, which shared its name with the function aspifmu.identify).
_MOVED_MODULES = {"model": "aspifmu.operators", "identify": "aspifmu.fitting"}
for _old, _new in _MOVED_MODULES.items():
    alias_module(f"{__name__}.{_old}", _new)
del _old, _new


def __getattr__(name):
    # `import aspifmu.model` binds the package; aspifmu.model then needs this lookup
    if name == "model":
        import sys
        return sys.modules[f"{__name__}.model"]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
