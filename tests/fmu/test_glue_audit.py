"""Issue 20's glue defects, each as the audit found it, and the strict audit itself
(tools/glue_audit.py) in a shorter version: no deferred refusal, every refusal names its
parameter, no crafted blob with an unreachable output accepted, random calls in strict mode
without a violation."""
import math
import sys
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException
from host import Host, fmi2Error, fmi2OK

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
glue_audit = pytest.importorskip("glue_audit", reason="tools/ is part of a checkout, not of the installed package")

REF, CTRL = "AspiReference", "AspiController"


def steps_succeed(h, n=300, dt=1e-3, t=0.0):
    for _ in range(n):
        assert h.status("fmi2DoStep", t, dt, 1) == fmi2OK, h.messages[-3:]
        t += dt
    return all(math.isfinite(h.get(v.name)) for v in h.md.modelVariables
               if v.causality == "output" and v.type == "Real")


@pytest.mark.parametrize("model_id,start,name", [
    # D1/D2: accepted at initialisation, a later step failed with "model defect: output xd = inf"
    (REF, {"amplitude": 1e308, "offset": 1e308}, "amplitude"),
    (REF, {"omega": 1e308}, "omega"),
    (REF, {"kind": 0, "offset": 1e13}, "offset"),
    (REF, {"kind": 2, "nSteps": 2, "stepLevel[2]": -1e300}, "stepLevel[2]"),
    # D3: refused naming an output ("output GammaAEff would be inf", "dxd would be inf")
    (CTRL, {"tauModel": 1e-300}, "tauModel"),
    (CTRL, {"tauModel": 5e-324}, "tauModel"),
    (REF, {"amplitude": 1e200, "omega": 1e200}, "amplitude"),
    (REF, {"amplitude": 1e308, "omega": 2.0}, "amplitude"),
    # the loop gain of these overflows: the smallest factor is named
    (CTRL, {"Mlow": -1e-300, "Mup": 1e-300, "satWidth": 1e-300, "DMax": 1e12}, "satWidth"),
])
def test_a_bad_parameter_is_refused_at_initialisation_naming_it(fmus, model_id, start, name):
    h = Host(fmus[model_id]).enter(**start)
    assert h.status("fmi2ExitInitializationMode") == fmi2Error
    assert h.last_error().startswith(f"fmi2ExitInitializationMode: {name} = "), h.last_error()
    h.free()


@pytest.mark.parametrize("start", [{"Mlow": -1e-300}, {"Mup": 1e-300}, {"satWidth": 1e-300},
                                   {"Mlow": -1e-300, "Mup": 1e-300}])
def test_a_funnel_of_extreme_factors_is_valid_and_steps(fmus, start):
    """D3: these were refused as "output stepLimitDelayed would be -inf" (an overflow in the step
    limit's formula, now written without G^2): the law is defined for them, and runs."""
    h = Host(fmus[CTRL]).init(x=1.8, **start)
    assert math.isfinite(h.get("stepLimitDelayed")) and h.get("stepLimitDelayed") >= 0.0
    assert steps_succeed(h)
    h.free()


def test_the_reference_within_its_limits_is_finite_at_every_time(fmus):
    """D1/D2: |offset| + |amplitude| and amplitude omega stay finite within +-1e12, also at a time
    at which omega t itself overflows."""
    for start_time in (0.0, 1e300):
        h = Host(fmus[REF]).init(start_time=start_time, amplitude=1e12, offset=-1e12, omega=1e12, phase=1e12)
        assert steps_succeed(h, 50, dt=1e-3 if start_time == 0.0 else 1e290, t=start_time)
        h.free()


@pytest.mark.parametrize("model_id,slot", [("AspiActuator", "p[16]"), (CTRL, "p[16]"), (CTRL, "c[8]"),
                                           (REF, "stepLevel[8]"), (REF, "stepTime[8]")])
def test_an_unused_slot_takes_no_nan_and_every_own_blob_is_accepted(fmus, model_id, slot):
    """D4: an unused slot set to NaN passed initialisation and steps, and then the FMU refused its
    own serialized state. Now the set is refused, naming the slot; a finite value is kept."""
    h = Host(fmus[model_id])
    with pytest.raises(FMICallException):
        h.set(**{slot: math.nan})
    assert h.last_error() == f"fmi2SetReal: {slot} = nan: a parameter must be a finite number " \
                             f"(vr {h.vr(slot)}); nothing was set"
    h.fmu.reset()
    h.init(**{slot: 1e300})
    assert steps_succeed(h, 20)
    assert h.load(h.blob()) == fmi2OK, h.last_error()
    h.free()


def test_an_input_may_still_be_set_to_nan_and_is_refused_at_the_step(fmus):
    h = Host(fmus[CTRL]).init()
    h.set(x=math.nan)
    assert h.status("fmi2DoStep", 0.0, 1e-3, 1) == fmi2Error
    assert "input x (vr 0) = nan is not finite" in h.last_error()
    h.free()


@pytest.mark.parametrize("model_id", [REF, CTRL, "AspiActuator"])
def test_no_crafted_blob_with_an_unreachable_output_is_accepted(fmus, model_id):
    """D5: a blob with a valid checksum whose outputs the FMU cannot reach from its state."""
    out = glue_audit.audit_blobs(fmus[model_id])
    assert out["crafted"] >= 2 and out["accepted"] == [], out


@pytest.mark.parametrize("edit,words", [
    ("zetaCap above zetaMaxEff", "zetaCap = "), ("zetaCap below zetaHat", "below zetaHat"),
    ("rho0 moved, no reset", "although funnelResets = 0"), ("v not the committed command", "committed last")])
def test_crafted_controller_outputs_are_refused_naming_them(fmus, edit, words):
    import layout
    from host import reseal
    h = Host(fmus[CTRL]).init(x=1.8)
    glue_audit._drive(h, 100)
    blob = h.blob()
    data = layout.data_of(CTRL, blob)
    glue_audit._controller_edits(h.md)[edit](data)
    assert h.load(reseal(layout.with_data(blob, data))) == fmi2Error
    assert "inconsistent model state in the blob" in h.last_error() and words in h.last_error(), h.last_error()
    h.free()


def test_crafted_reference_outputs_are_refused_naming_the_signal(fmus):
    import layout
    from host import reseal
    h = Host(fmus[REF]).init()
    glue_audit._drive(h, 100)
    blob = h.blob()
    data = layout.data_of(REF, blob)
    data.xd += 1e-9
    assert h.load(reseal(layout.with_data(blob, data))) == fmi2Error
    assert "not the signal of kind 1 at t = 0.1" in h.last_error(), h.last_error()
    h.free()


@pytest.mark.slow
def test_strict_audit_of_the_bad_parameters(fmu):
    out = glue_audit.audit_parameters(fmu, pairs=30, steps=40)
    assert out["cases"] > 400 and out["accepted"] > 100 and out["refused_at_init"] > 50, out
    assert out["refused_at_set"] > 50, out  # NaN and infinities of every parameter
    assert (out["deferred"], out["unnamed"], out["own_blob_refused"]) == ([], [], []), out


@pytest.mark.slow
def test_strict_audit_of_random_calls(tmp_path):
    from aspifmu.fmubuild import model_ids
    out = glue_audit.audit_calls(model_ids(), 40000, workdir=tmp_path)
    for model_id, counts in out.items():
        assert counts["exit"] == 0 and counts["violations"] == 0, (model_id, counts)
        assert counts["calls"] >= 40000 and counts["own_blobs_ok"] > 100, (model_id, counts)


def test_unsorted_step_times_name_both_neighbours(fmus):
    """Found by the strict audit: stepTime[5] = 1e300 was refused as "stepTime[6] = 6" only."""
    h = Host(fmus[REF]).enter(kind=2, nSteps=8, **{"stepTime[5]": 1e300})
    assert h.status("fmi2ExitInitializationMode") == fmi2Error
    assert "stepTime[6] = 6: must be later than stepTime[5] = 1e+300" in h.last_error(), h.last_error()
    h.free()
