"""Every parameter and input start value of both FMUs against every kind of bad value
(issue 14, defect 4): NaN, +-inf, +-1e308, 0, a negative value, unsorted where order
matters, beyond capacity. Each value is either refused -- when set (a parameter NaN or
infinite, also in an unused slot) or at fmi2ExitInitializationMode -- with a message naming
the variable, or accepted -- and then only when listed below with the reason
-- after which steps with it succeed (no bad value is accepted at initialisation and refused
only later)."""
import math
import re

import pytest
from fmpy.fmi1 import FMICallException
from host import Host, fmi2Error, fmi2OK

ACT, CTRL = "AspiActuator", "AspiController"
N_PLAY, N_SHIFT = 8, 3  # the default model's operators in use
INT_MAX, INT_MIN = 2 ** 31 - 1, -2 ** 31

REAL_VALUES = {"nan": math.nan, "+inf": math.inf, "-inf": -math.inf, "+1e308": 1e308,
               "-1e308": -1e308, "zero": 0.0, "negative": -1.0}
INTEGER_VALUES = {"zero": 0, "negative": -1, "int max": INT_MAX, "int min": INT_MIN}
CAPACITY = {"nPlay": 16, "nShift": 8}  # beyond capacity: capacity + 1
ORDERED = {"vMin": "vMax", "rhoInf": "rho0", "zetaMin": "zetaMax", "D0": "DMax"}  # lower < upper


def slot(name):
    """('p', 3) for 'p[3]', else (name, None)."""
    m = re.fullmatch(r"(\w)\[(\d+)\]", name)
    return (m.group(1), int(m.group(2))) if m else (name, None)


def unused(name):
    """Entries beyond nPlay / nShift are not part of the model: any value is accepted."""
    base, i = slot(name)
    return (base in "pr" and i is not None and i > N_PLAY) or (base in "qc" and i is not None and i > N_SHIFT)


# The values that are valid, by variable and kind, each with its reason.
VALID = {
    # in the model's domain (docs/model.md section 2): weights and thresholds >= 0, g1, g2 >= 0
    **{(f"p[{i}]", "zero"): "a play weight of 0 switches that play off" for i in range(1, N_PLAY + 1)},
    ("r[1]", "zero"): "r[1] = 0 is a play without dead band, still sorted",
    **{(f"q[{j}]", "zero"): "a shift weight of 0 switches that shift off" for j in range(1, N_SHIFT + 1)},
    ("g1", "zero"): "g(v) = g2 is allowed", ("g2", "zero"): "g(v) = -g1 v^2 is allowed",
    ("nPlay", "zero"): "a model with no plays (only p0 v + H)", ("nShift", "zero"): "a model without shifts",
}
VALID_ACT = {
    ("x0", "zero"): "any finite initial displacement", ("x0", "negative"): "any finite initial displacement",
    ("v", "zero"): "any input within +-1e12 A", ("v", "negative"): "any input within +-1e12 A",
    ("sensorResolution", "zero"): "0 = ideal sensor", ("noiseStd", "zero"): "0 = no noise",
    **{("seed", k): "every int is a seed" for k in INTEGER_VALUES},
}
VALID_CTRL = {
    **{(g, "zero"): "a gain of 0 switches that part of the law off" for g in ("k1", "etaZeta", "GammaA", "etaD")},
    ("lambda", "zero"): "a constant funnel", ("a0", "zero"): "any finite initial aHat",
    ("a0", "negative"): "any finite initial aHat", ("D0", "zero"): "DHat starts at its lower bound",
    ("DMax", "zero"): "DHat held at 0 (D0 = 0 <= DMax)", ("mode", "zero"): "mode 0: the compensator alone",
    ("vMin", "zero"): "0 < vMax", ("vMin", "negative"): "-1 < vMax",
    ("vMax", "zero"): "vMin < 0", ("vMax", "negative"): "vMin = -6 < -1",
    ("Mlow", "negative"): "Mlow < 0 is the domain",
    ("tauMin", "zero"): "tauMin = 0 means tauMin = tauModel", ("filterTau", "zero"): "0 = no filter",
    # the law bounds every intermediate value (ppc.h, ASPI_PPC_LIMIT): any finite measurement
    # or reference gives finite outputs, so the inputs have no magnitude limit
    **{(i, k): "any finite input" for i in ("x", "xd", "dxd") for k in ("zero", "negative", "+1e308", "-1e308")},
}


def cases(md, model_id):
    """(variable, kind, value) for every parameter and input start value."""
    start = {v.name: v for v in md.modelVariables}
    out = []
    for v in md.modelVariables:
        if v.causality not in ("parameter", "input"):
            continue
        values = dict(REAL_VALUES) if v.type == "Real" else dict(INTEGER_VALUES)
        if v.name in CAPACITY:
            values["capacity"] = CAPACITY[v.name] + 1
            values.update({f"{v.name}={n}": n for n in range(N_PLAY + 1 if v.name == "nPlay" else N_SHIFT + 1,
                                                             CAPACITY[v.name] + 1)})
        if v.name == "mode":
            values["unknown mode"] = 3  # 0, 1 and 2 are modes
        base, i = slot(v.name)
        if base == "r" and 1 <= i <= N_PLAY:  # unsorted: below the previous threshold, or above the next
            neighbour = f"r[{i - 1}]" if i > 1 else f"r[{i + 1}]"
            values["unsorted"] = float(start[neighbour].start) + (-0.01 if i > 1 else 0.01)
        if v.name in ORDERED:  # the lower bound above the upper one
            values["unsorted"] = float(start[ORDERED[v.name]].start) * 2 + 1
        out += [(v.name, kind, value) for kind, value in values.items()]
    return out


def expected_valid(model_id, name, kind):
    """The reason a value is accepted, or None."""
    if unused(name):
        return "entries beyond nPlay / nShift are ignored"
    if kind.startswith("nShift="):
        return "the default slots 4..8 have q = 0, c = 1: a valid model of up to 8 shifts"
    table = {**VALID, **(VALID_ACT if model_id == ACT else VALID_CTRL)}
    return table.get((name, kind))


def run_steps(h, model_id, name, n=200):
    """n steps with moving inputs (the variable under test keeps its value); all must succeed."""
    t, dt = 0.0, 1e-3
    for k in range(n):
        values = {"v": 5.0 * math.sin(7.0 * t)} if model_id == ACT else \
            {"x": 1.8 * math.cos(t), "xd": 5.0 * math.sin(t), "dxd": 5.0 * math.cos(t)}
        h.set(**{key: val for key, val in values.items() if key != name})
        status = h.status("fmi2DoStep", t, dt, 1)
        assert status in (fmi2OK, 1), (name, k, h.messages[-3:])
        t += dt
    for v in h.md.modelVariables:
        if v.causality == "output" and v.type == "Real":
            assert math.isfinite(h.get(v.name)), (name, v.name)


@pytest.mark.parametrize("model_id", [ACT, CTRL])
def test_every_start_value_is_refused_by_its_name_or_accepted_for_good(fmus, model_id):
    first = Host(fmus[model_id])
    all_cases = cases(first.md, model_id)
    first.free()
    problems, refused, accepted = [], 0, 0
    for name, kind, value in all_cases:
        h = Host(fmus[model_id])
        try:
            # no slot, used or not, takes NaN or an infinity (issue 20, D4)
            reason = None if kind in ("nan", "+inf", "-inf") else expected_valid(model_id, name, kind)
            try:
                h.enter(**{name: value})
                status = h.status("fmi2ExitInitializationMode")
            except FMICallException:  # a parameter NaN or infinite is refused when set (issue 20, D4)
                status = fmi2Error
                if h.vars[name].causality != "parameter" or math.isfinite(value):
                    problems.append(f"{name} = {value!r} ({kind}) refused at the set: {h.last_error()}")
            if status == fmi2Error:
                refused += 1
                text = h.last_error().split(": ", 1)[1]
                if reason:
                    problems.append(f"{name} = {value!r} ({kind}) refused although valid ({reason}): {text}")
                elif not re.search(r"(?<![\w\[])" + re.escape(name) + r"(?![\w\[])", text):
                    problems.append(f"{name} = {value!r} ({kind}) refused without naming it: {text}")
            else:
                accepted += 1
                if not reason:
                    problems.append(f"{name} = {value!r} ({kind}) accepted but not listed as valid")
                else:
                    run_steps(h, model_id, name)
        finally:
            h.free()
    assert not problems, "\n".join(problems)
    assert refused > 200 and accepted > 50, (refused, accepted)  # the table was really exercised


@pytest.mark.parametrize("model_id,start,names", [
    (CTRL, {"rho0": 1e308}, ["rho0"]),           # was "output funnelLow ... would be -inf"
    (ACT, {"v": 1e308}, ["v"]),                  # was "output u"
    (ACT, {"p0": 1e308}, ["p0"]),                # was accepted, failing steps later as "output x"
    (ACT, {"p[3]": 1e308}, ["p[3]"]),
    (ACT, {"noiseStd": 1e308}, ["noiseStd"]),
    (ACT, {"r[5]": 1.0}, ["r[5]", "r[4]", "nPlay"]),  # unsorted: both thresholds and nPlay named
    (ACT, {"r[4]": 10.0}, ["r[5]", "r[4]"]),
    (ACT, {"nPlay": 9}, ["r[9]", "nPlay"]),      # the default (unset) slot 9 taken in by nPlay
    (CTRL, {"nPlay": 16}, ["r[9]", "nPlay"]),
    (CTRL, {"p0": 1e300, "vMax": 6.0}, ["p0"]),  # a model that overflows inside the current limits
])
def test_messages_name_the_variable_to_change(fmus, model_id, start, names):
    h = Host(fmus[model_id]).enter(**start)
    assert h.status("fmi2ExitInitializationMode") == fmi2Error
    text = h.last_error()
    for name in names:
        assert name in text, (name, text)
    h.free()


def test_an_input_beyond_the_actuators_range_is_refused_at_the_step_naming_it(fmus):
    h = Host(fmus[ACT]).init(v=2.0)
    before = (h.get("x"), h.get("u"))
    h.set(v=1e13)
    assert h.status("fmi2DoStep", 0.0, 1e-3, 1) == fmi2Error
    assert "v = 1e+13: the input must be finite and within +-1e+12 A" in h.last_error(), h.messages
    assert (h.get("x"), h.get("u")) == before  # the step changed nothing
    h.free()
