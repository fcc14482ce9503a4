"""The paper's run is written once, in aspifmu.run.

The grep test reads every Python file of python/aspifmu and tools/ (aspifmu/run.py
excepted) with ``ast`` and fails on a binding of one of the run's settings to the paper's
value -- a keyword argument, a parameter default, an assignment (also tuple against tuple),
or a string key of a dict literal whose name, case- and underscore-insensitive, is in
``SETTINGS`` and whose literal value is the paper's (e.g. ``stop_time=45.0``,
``"x0": 1.8``, ``TAU = 0.1``, ``v_limits=(-6.0, 6.0)``, ``step=1e-3``) -- and on the
sensor's quantisation 0.03553 written anywhere as a number. Other uses of 0.1, 6.0 or 1e-3
(tolerances, unit factors, a fit's margins) are other quantities and are not looked at;
docstrings and comments neither. tools/closed_loop.c is checked for the C literals of the
run, which it takes from its command line and aspi_defaults.h instead.
"""
from __future__ import annotations

import ast
import dataclasses
import re
from pathlib import Path

import pytest
from aspifmu import presets
from aspifmu.fmubuild import defaults as fmu_defaults
from aspifmu.run import PAPER, SENSOR, LoopConfig

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "aspifmu"

#: setting name (lower case, no underscores) -> the paper's value
SETTINGS = {
    "stoptime": PAPER.stop_time, "step": PAPER.step, "stepsize": PAPER.step,
    "tau": PAPER.tau, "taumodel": PAPER.tau, "x0": PAPER.x0,
    "amplitude": PAPER.amplitude, "omega": PAPER.omega,
    "vmin": PAPER.v_min, "vmax": PAPER.v_max, "vlimit": PAPER.v_max,
    "vlimits": (PAPER.v_min, PAPER.v_max),
    "resolution": SENSOR.resolution, "sensorresolution": SENSOR.resolution,
    "noise": SENSOR.noise_std, "noisestd": SENSOR.noise_std,
}


def _literal(node):
    try:
        value = ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        return None
    return None if isinstance(value, (str, bool, bytes)) else value


def _bindings(tree):
    """(name, value node) of every keyword, parameter default, assignment and dict key."""
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg:
            yield node.arg, node.value
        elif isinstance(node, (ast.Assign, ast.AnnAssign)) and node.value is not None:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                if isinstance(t, ast.Name):
                    yield t.id, node.value
                elif isinstance(t, ast.Tuple) and isinstance(node.value, ast.Tuple) \
                        and len(t.elts) == len(node.value.elts):
                    yield from ((e.id, v) for e, v in zip(t.elts, node.value.elts, strict=False)
                                if isinstance(e, ast.Name))
        elif isinstance(node, ast.Dict):
            yield from ((k.value, v) for k, v in zip(node.keys, node.values, strict=False)
                        if isinstance(k, ast.Constant) and isinstance(k.value, str))
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            a = node.args
            positional = a.posonlyargs + a.args
            yield from ((p.arg, d) for p, d in zip(positional[len(positional) - len(a.defaults):],
                                                    a.defaults, strict=False))
            yield from ((p.arg, d) for p, d in zip(a.kwonlyargs, a.kw_defaults, strict=False) if d is not None)


def paper_literals(path: Path):
    """'file:line: name = value' of each of the paper's settings written as a literal."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    where = path.relative_to(ROOT) if ROOT in path.parents else path.name
    found = [f"{where}:{n.lineno}: {SENSOR.resolution!r}" for n in ast.walk(tree)
             if isinstance(n, ast.Constant) and n.value == SENSOR.resolution]
    for name, node in _bindings(tree):
        want = SETTINGS.get(name.lower().replace("_", ""))
        value = _literal(node)
        if want is not None and value is not None and value == want:
            found.append(f"{where}:{node.lineno}: {name} = {value!r}")
    return found


def _python_files():
    files = sorted(PACKAGE.rglob("*.py")) + sorted((ROOT / "tools").glob("*.py"))
    return [f for f in files if f != PACKAGE / "run.py"]


def test_the_papers_run_is_written_only_in_aspifmu_run():
    found = [hit for f in _python_files() for hit in paper_literals(f)]
    assert not found, "the paper's run settings written outside aspifmu/run.py " \
        "(take them from aspifmu.run.PAPER / SENSOR):\n" + "\n".join(found)


@pytest.mark.parametrize("source, hits", [
    ("def f(stop_time=45.0, step=1e-3): pass", 2),
    ("run = {'x0': 1.8, 'tauModel': 0.1}", 2),
    ("STOP, STEP = 20.0, 0.001", 1),
    ("f(v_limits=(-6.0, 6.0), resolution=0.0)", 1),
    ("g = 0.03553 * k", 1),
    ("TOL = 0.1\nf(step=h, tau=PAPER.tau)\nc = (1.1, 1.8)", 0),
])
def test_the_grep_finds_what_it_looks_for(tmp_path, source, hits):
    path = tmp_path / "sample.py"
    path.write_text(source)
    assert len(paper_literals(path)) == hits


def test_the_c_loop_takes_the_run_from_outside():
    text = (ROOT / "tools" / "closed_loop.c").read_text()
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    for literal in ("45.0", "1.8", "0.03553", "0.01", "1e-3", "0.1", "b7d3c2a4"):
        assert literal not in code, literal


def test_paper_preset_is_loop_config_paper():
    """presets/paper.json is the serialised PAPER."""
    p = presets.load("paper")
    assert (p.step, p.stop_time, p.algorithm) == (PAPER.step, PAPER.stop_time, PAPER.algorithm)
    assert p.reference.to_dict() == {"kind": "sine", "amplitude": PAPER.amplitude,
                                     "omega": PAPER.omega}
    assert dict(p.plant) == {"tau": PAPER.tau, "x0": PAPER.x0}
    assert dict(p.controller) == {"mode": 1, "tauModel": PAPER.tau}


def test_fmu_defaults_are_the_papers_run():
    d = fmu_defaults.PAPER
    assert (d.tau, d.v_min, d.v_max, d.step) == (PAPER.tau, PAPER.v_min, PAPER.v_max, PAPER.step)


def test_replace_names_an_unknown_setting_and_keeps_the_rest():
    short = PAPER.replace(stop_time=10.0)
    assert short.stop_time == 10.0 and dataclasses.replace(short, stop_time=PAPER.stop_time) == PAPER
    with pytest.raises(ValueError, match="no setting stoptime"):
        PAPER.replace(stoptime=10.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        PAPER.tau = 1.0  # type: ignore[misc]


def test_with_params_takes_the_actuators_tau_limits_and_step():
    from aspifmu.paramfile import ActuatorParameters
    from aspifmu.params import paper_parameters

    actuator = ActuatorParameters(aspi=paper_parameters(), tau=0.005, sample_time=None,
                                  current_range=(-4.0, 5.0))
    run = LoopConfig().with_params(actuator)
    assert run.tau == 0.005 and (run.v_min, run.v_max) == actuator.current_limits()
    assert run.step == actuator.default_step() < PAPER.step
    assert run.controller_start()["tauModel"] == run.plant_start()["tau"] == 0.005


def test_sweep_base_keeps_tau_model_at_the_papers_value():
    from aspifmu.sweep.base import base_config

    config = base_config("paper")
    assert config["controller"]["tauModel"] == config["plant"]["tau"] == PAPER.tau
    assert (config["controller"]["vMin"], config["controller"]["vMax"]) == (PAPER.v_min, PAPER.v_max)
