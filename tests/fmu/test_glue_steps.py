"""fmi2DoStep's checks of time, step size, stop time and inputs (the shared glue), for every
FMU. Regression tests of issue 14's defects 1 (time overflow, non-advancing time) and 5 (the
stop time), and the status functions' fmi2Discard messages (defect 3)."""
import math

import pytest
from host import DO_STEP_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED, Host, fmi2Discard, fmi2Error, fmi2OK


def real_inputs(h):
    return [v.name for v in h.md.modelVariables if v.causality == "input" and v.type == "Real"]


def last_successful_time(h):
    return h.fmu.getRealStatus(LAST_SUCCESSFUL_TIME)


@pytest.mark.parametrize("t0,h1,h2", [(0.0, 1e308, 1e308), (0.0, 1.7e308, 1.7e308), (1e308, 5e307, 1e308)])
def test_a_step_whose_end_overflows_is_refused(fmu, t0, h1, h2):
    """Defect 1: doStep(0, 1e308) then doStep(1e308, 1e308) made the time inf."""
    h = Host(fmu).init(start_time=t0)
    assert h.status("fmi2DoStep", t0, h1, 1) == fmi2OK
    t1 = t0 + h1
    assert h.status("fmi2DoStep", t1, h2, 1) == fmi2Error
    assert "the step would end at t = inf" in h.last_error(), h.messages
    h.fmu.reset()
    h.init(start_time=t0)
    h.fmu.doStep(t0, h1)
    saved = h.fmu.getFMUstate()
    h.status("fmi2DoStep", t1, h2, 1)
    assert math.isfinite(last_successful_time(h)) and last_successful_time(h) == t1
    # the state it serializes is accepted by its own deserializer
    h.fmu.setFMUstate(saved)
    assert h.load(h.blob()) == fmi2OK
    h.free()


def test_a_step_that_does_not_advance_the_time_is_refused(fmu):
    """Defect 1: with startTime = 1e17 and h = 1e-3, t + h == t: the model advanced by h while
    the time stood still."""
    h = Host(fmu).init(start_time=1e17)
    before = h.blob()
    assert h.status("fmi2DoStep", 1e17, 1e-3, 1) == fmi2Error
    assert "does not advance the time" in h.last_error() and "communicationStepSize = 0.001" in h.last_error()
    assert last_successful_time(h) == 1e17
    assert h.blob()[80:-8] == before[80:-8]  # the model data did not move
    h.fmu.reset()
    h.init(start_time=1e17)
    h.fmu.doStep(1e17, 16.0)  # a step the double resolution of 1e17 can express
    assert last_successful_time(h) == 1e17 + 16.0
    h.free()


@pytest.mark.parametrize("stop,steps,ok", [
    (0.3, [0.1, 0.1, 0.1], True),           # 0.1 + 0.1 + 0.1 = 0.30000000000000004: within the tolerance
    (1.0, [0.1] * 10, True),
    (0.3, [0.1, 0.1, 0.1000001], False),     # beyond by 1e-7
    (0.3, [0.1, 0.1, 0.1, 0.1], False),
    (5.0, [2.5, 2.5], True),
    (5.0, [2.5, 2.5000001], False),
])
def test_steps_beyond_a_defined_stop_time_are_refused(fmu, stop, steps, ok):
    """Defect 5: a defined stop time is enforced with a relative tolerance (1e-9 of max(1, stop)),
    as in the standard's example FMUs."""
    h = Host(fmu).init(start_time=0.0, stop_time=stop)
    t, statuses = 0.0, []
    for step in steps:
        statuses.append(h.status("fmi2DoStep", t, step, 1))
        if statuses[-1] != fmi2OK:
            break
        t += step
    if ok:
        assert statuses == [fmi2OK] * len(steps), h.messages
    else:
        assert statuses[-1] == fmi2Error and statuses[:-1] == [fmi2OK] * (len(statuses) - 1)
        assert f"beyond stopTime = {stop:.16g} " in h.last_error(), h.messages
        assert last_successful_time(h) == t and t <= stop * (1 + 1e-9)
    h.free()


def test_no_stop_time_means_no_limit(fmu):
    h = Host(fmu).init(start_time=0.0)
    h.fmu.doStep(0.0, 1e6)
    assert last_successful_time(h) == 1e6
    h.free()


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_input_is_refused_naming_it_and_the_state_kept(fmu, bad):
    h = Host(fmu).init()
    h.fmu.doStep(0.0, 1e-3)
    inputs = real_inputs(h)
    if not inputs:
        pytest.skip("this FMU has no Real input")  # h12's reference-signal FMU, for example
    before = h.blob()
    for name in inputs:
        h.fmu.setFMUstate(saved := h.fmu.getFMUstate())
        h.set(**{name: bad})
        assert h.status("fmi2DoStep", 1e-3, 1e-3, 1) == fmi2Error
        assert f"input {name} (vr {h.vr(name)})" in h.last_error()
        h.fmu.setFMUstate(saved)
        assert h.blob() == before
        h.fmu.freeFMUstate(saved)
    h.free()


@pytest.mark.parametrize("function,kind,ok_kind", [
    ("fmi2GetStatus", 1, DO_STEP_STATUS), ("fmi2GetRealStatus", DO_STEP_STATUS, LAST_SUCCESSFUL_TIME),
    ("fmi2GetIntegerStatus", DO_STEP_STATUS, None), ("fmi2GetBooleanStatus", 0, TERMINATED),
    ("fmi2GetStringStatus", 4, None)])
def test_status_kinds_that_do_not_apply_are_discarded_with_a_message(fmu, function, kind, ok_kind):
    """Defect 3: fmi2Discard without a logger message. FMI 2.0 expects one with every fmi2Discard."""
    import ctypes
    value = {"fmi2GetStatus": ctypes.c_int, "fmi2GetRealStatus": ctypes.c_double,
             "fmi2GetIntegerStatus": ctypes.c_int, "fmi2GetBooleanStatus": ctypes.c_int,
             "fmi2GetStringStatus": ctypes.c_char_p}[function]()
    h = Host(fmu).init()
    h.fmu.doStep(0.0, 0.25)
    before = h.last_message()
    assert h.status(function, kind, ctypes.byref(value)) == fmi2Discard
    assert h.last_message() is not before
    status, category, text = h.messages[-1]
    assert (status, category) == (fmi2Discard, "logStatusWarning")
    assert text.startswith(f"{function}: status kind {kind} does not apply"), text
    if ok_kind is not None:
        assert h.status(function, ok_kind, ctypes.byref(value)) == fmi2OK
    h.fmu.doStep(0.25, 0.25)  # a Discard does not end the simulation
    h.free()
