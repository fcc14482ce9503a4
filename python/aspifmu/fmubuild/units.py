"""Units of the variable table expressed in SI base units for ``<UnitDefinitions>``."""
from __future__ import annotations

import re

__all__ = ["BASE_ORDER", "unit_definition"]

_UNIT_TOKENS = {  # token -> (SI base exponents, factor)
    "m": ({"m": 1}, 1.0), "mm": ({"m": 1}, 1e-3), "um": ({"m": 1}, 1e-6), "nm": ({"m": 1}, 1e-9),
    "A": ({"A": 1}, 1.0), "mA": ({"A": 1}, 1e-3),
    "s": ({"s": 1}, 1.0), "ms": ({"s": 1}, 1e-3),
    "V": ({"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0),
    "rad": ({"rad": 1}, 1.0), "1": ({}, 1.0),
}

# attribute order of <BaseUnit> in the FMI 2.0 schema
BASE_ORDER = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]


def unit_definition(unit: str) -> tuple[dict[str, int], float] | None:
    """SI base exponents and factor of a unit such as ``"um/A2"``, ``"um2/s2"``, ``"1/s"``.

    Returns
    -------
    tuple or None
        ``(exponents, factor)``, or None for the empty unit.

    Raises
    ------
    RuntimeError
        If a token is not a known unit with an integer power.
    """
    if not unit:
        return None
    num, _, den = unit.partition("/")
    exps: dict[str, int] = {}
    factor = 1.0
    for part, sign in ((num, 1), (den, -1)):
        if not part and sign == -1:
            continue
        for tok in part.split("."):
            m = re.fullmatch(r"([A-Za-z]+|1)(\d*)", tok)
            if not m or m.group(1) not in _UNIT_TOKENS:
                raise RuntimeError(f"unit {unit!r}: cannot express {tok!r} in SI base units; "
                                   f"known: {', '.join(sorted(_UNIT_TOKENS))} with integer powers")
            base, f = _UNIT_TOKENS[m.group(1)]
            power = int(m.group(2) or 1) * sign
            for k, e in base.items():
                exps[k] = exps.get(k, 0) + e * power
            factor *= f ** power
    return {k: v for k, v in exps.items() if v}, factor
