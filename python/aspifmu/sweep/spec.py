"""Sweep specifications: a TOML file (or a dict) -> the list of runs.

Format (documented in docs/sweeps.md)::

    [base]                    # the configuration every run starts from
    preset = "paper"          # or params = "PARAMS.json" (relative to the spec file)
    stop_time = 10.0          # s
    step = 1e-3               # s (also a factor)
    algorithm = "gauss-seidel"
    tau_model = "tau"         # any factor as a constant; "tau": follow the actuator's tau
    [factors]                 # grids: every combination, first factor slowest
    weight_scale = [0.7, 1.0, 1.3]
    [random]                  # random draws, combined with every grid point
    noise_std = {uniform = [0.0, 0.05]}
    tau = {loguniform = [1e-3, 0.1]}
    noise_seed = {integers = [1, 1000]}       # inclusive
    model_structure = {choice = ["aspi", "pi"]}
    [sampling]
    seed = 1                  # seed of the random draws
    draws = 20                # number of draws
    [plot]                    # axes of the pass/fail map
    x = "weight_scale"
    y = "noise_std"

The factor names are those of ``aspifmu.sweep.FACTORS``. A run is a grid point combined
with a draw; its configuration is the base with the base constants, then the run's factor
values applied (``Spec.runs()``).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from typing import Any, Dict, List

import numpy as np

from .base import base_config
from .factors import FACTORS, factor

__all__ = ["Spec", "Run", "load_spec", "run_id"]

_BASE_KEYS = ("preset", "params", "stop_time", "algorithm")
_DISTRIBUTIONS = ("uniform", "loguniform", "integers", "choice")
_SECTIONS = ("base", "factors", "random", "sampling", "plot")


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its position, its factor values and its resolved configuration."""

    index: int
    factors: Dict[str, Any]
    config: Dict[str, Any]


def _check_value(name, value, where):
    f = factor(name)
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"{where} {name} = {value!r}: expected a number"
                         + (" or a name" if f.kind == "choice" else ""))
    if f.kind == "choice":
        if not isinstance(value, str):
            raise ValueError(f"{where} {name} = {value!r}: expected a name (a string)")
        return value
    if isinstance(value, str):
        if where == "[base]" and f.kind == "real" and value in FACTORS and value != name:
            return value  # follows another factor (resolved per run)
        raise ValueError(f"{where} {name} = {value!r}: expected a number")
    if f.kind == "integer":
        if float(value) != int(value):
            raise ValueError(f"{where} {name} = {value!r}: expected an integer")
        return int(value)
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{where} {name} = {value!r}: expected a finite number")
    return value


def _draws(random, sampling):
    """The random draws: a list of {factor: value} dicts (one per draw)."""
    if not random:
        return [{}]
    seed = sampling.get("seed")
    draws = sampling.get("draws")
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise ValueError("[sampling] seed: an integer seed is needed for the [random] draws")
    if not isinstance(draws, int) or isinstance(draws, bool) or draws < 1:
        raise ValueError("[sampling] draws: the number of random draws (an integer >= 1)")
    rng = np.random.default_rng(seed)
    columns = {}
    for name in random:  # the file's order: each factor draws all its values in turn
        dist = random[name]
        if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in _DISTRIBUTIONS:
            raise ValueError(f"[random] {name}: expected one of {{uniform = [lo, hi]}}, "
                             "{loguniform = [lo, hi]}, {integers = [lo, hi]}, "
                             "{choice = [...]}")
        kind, args = next(iter(dist.items()))
        if not isinstance(args, list) or not args:
            raise ValueError(f"[random] {name}: {kind} needs a list")
        if kind == "choice":
            picks = rng.integers(0, len(args), size=draws)
            columns[name] = [_check_value(name, args[i], "[random]") for i in picks]
            continue
        if len(args) != 2:
            raise ValueError(f"[random] {name}: {kind} needs [low, high]")
        lo, hi = (_check_value(name, a, "[random]") for a in args)
        if not lo <= hi or (kind == "loguniform" and lo <= 0):
            raise ValueError(f"[random] {name}: {kind} needs low <= high"
                             + (" and low > 0" if kind == "loguniform" else ""))
        if kind == "uniform":
            vals = rng.uniform(lo, hi, size=draws)
        elif kind == "loguniform":
            vals = np.exp(rng.uniform(math.log(lo), math.log(hi), size=draws))
        else:
            vals = rng.integers(int(lo), int(hi) + 1, size=draws)
        columns[name] = [_check_value(name, v.item(), "[random]") for v in vals]
    return [{name: columns[name][d] for name in columns} for d in range(draws)]


def _read(config, name):
    """The value a real factor currently has in a configuration (for "follows")."""
    f = FACTORS[name]
    probe = copy.deepcopy(config)
    sentinel = object()
    try:
        f.apply(probe, sentinel)
    except TypeError:  # a factor that scales rather than sets a value
        raise ValueError(f"[base]: factor {name!r} cannot be followed (use a number)") from None
    for section in ("plant", "controller", "reference"):
        for key, value in probe[section].items():
            if value is sentinel:
                return config[section].get(key)
    for key, value in probe.items():
        if value is sentinel:
            return config.get(key)
    raise ValueError(f"[base]: factor {name!r} cannot be followed (use a number)")


@dataclass
class Spec:
    """A parsed sweep specification (see the module docstring for the format)."""

    base: Dict[str, Any] = field(default_factory=dict)
    factors: Dict[str, List[Any]] = field(default_factory=dict)
    random: Dict[str, Dict[str, Any]] = field(default_factory=dict)
    sampling: Dict[str, Any] = field(default_factory=dict)
    plot: Dict[str, str] = field(default_factory=dict)
    root: str = "."          # folder that relative paths (base.params) are read from

    def __post_init__(self):
        for name, values in self.factors.items():
            if not isinstance(values, list) or not values:
                raise ValueError(f"[factors] {name}: expected a non-empty list of values")
            self.factors[name] = [_check_value(name, v, "[factors]") for v in values]
        both = set(self.factors) & set(self.random)
        if both:
            raise ValueError(f"factor {sorted(both)[0]!r} is both in [factors] and [random]")
        self.constants = {}
        for key, value in self.base.items():
            if key in _BASE_KEYS:
                continue
            if key in self.factors or key in self.random:
                raise ValueError(f"[base] {key}: also a swept factor; give it in one place")
            self.constants[key] = _check_value(key, value, "[base]")
        for key in self.random:
            factor(key)
        self._draws = _draws(self.random, self.sampling)
        for axis in ("x", "y"):
            name = self.plot.get(axis)
            if name is not None and name not in self.swept:
                raise ValueError(f"[plot] {axis} = {name!r}: not a swept factor "
                                 f"({', '.join(self.swept) or 'none'})")
        stop = self.base.get("stop_time")
        if stop is not None and (isinstance(stop, bool) or not isinstance(stop, (int, float))
                                 or not stop > 0):
            raise ValueError(f"[base] stop_time = {stop!r}: expected a positive number (s)")

    @property
    def swept(self) -> List[str]:
        """Names of the swept factors (grid first, then random), the rows' factor columns."""
        return list(self.factors) + list(self.random)

    def __len__(self):
        return math.prod(len(v) for v in self.factors.values()) * len(self._draws)

    def base_config(self) -> Dict[str, Any]:
        params = self.base.get("params")
        if params is not None:
            params = os.path.join(self.root, params)
        config = base_config(self.base.get("preset"), params)
        for key in ("stop_time", "algorithm"):
            if key in self.base:
                config[key] = self.base[key]
        return config

    def runs(self) -> List[Run]:
        """Every run in order (grid points slowest, draws fastest)."""
        base = self.base_config()
        out = []
        names = list(self.factors)
        for point in itertools.product(*self.factors.values()):
            for draw in self._draws:
                values = dict(zip(names, point, strict=False), **draw)
                config = copy.deepcopy(base)
                follows = {}
                for name, value in {**self.constants, **values}.items():
                    if isinstance(value, str) and FACTORS[name].kind == "real":
                        follows[name] = value
                    else:
                        FACTORS[name].apply(config, value)
                for name, other in follows.items():
                    FACTORS[name].apply(config, _read(config, other))
                out.append(Run(len(out), values, config))
        return out


def load_spec(path: "str | os.PathLike") -> Spec:
    """Read a sweep specification (TOML); ValueError naming the table and key at fault."""
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML ({exc})") from None
    unknown = sorted(set(data) - set(_SECTIONS))
    if unknown:
        raise ValueError(f"{path}: unknown table [{unknown[0]}] (tables: "
                         f"{', '.join(_SECTIONS)})")
    try:
        return Spec(**{k: data.get(k, {}) for k in _SECTIONS},
                    root=os.path.dirname(os.path.abspath(path)))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def run_id(config: Dict[str, Any], fmus: Dict[str, Any]) -> str:
    """Id of a run: a hash of its fully resolved configuration and the FMUs' identities
    (GUID, version, file hash) and this package's version."""
    from .. import __version__

    text = json.dumps({"config": config, "fmus": fmus, "aspifmu": __version__},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:20]
