"""aspifmu: the asymmetric shifting Prandtl-Ishlinskii (ASPI) hysteresis model of
Li, Su and Chen (2014) as FMI 2.0 co-simulation FMUs, with identification,
compensation and closed-loop experiments in Python.

Every model equation is computed by the C core in fmu_src/sources/ (through the
Cython extension aspifmu._core), the same code the FMUs run.
"""
from .params import AspiParameters, paper_parameters, start_values
from .model import (CompensationError, compensation_error, hysteresis, inverse_hysteresis,
                    inverse_hysteresis_detail, pi_inverse, pi_operator, shift_part)
from .identify import IdentificationReport, identify

from ._version import __version__

__all__ = [
    "AspiParameters", "paper_parameters", "start_values",
    "hysteresis", "inverse_hysteresis", "inverse_hysteresis_detail", "pi_inverse",
    "pi_operator", "shift_part", "compensation_error", "CompensationError",
    "identify", "IdentificationReport",
]
