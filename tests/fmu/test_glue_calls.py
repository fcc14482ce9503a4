"""The call-sequence rules, argument checks and logging of the shared glue, for every FMU.
The scenarios are the named seq_* functions of scenarios.py, run in one child process per FMU
(a crash fails the test instead of killing pytest)."""
import pytest
import scenarios
from host import Host, fmi2Error, run_in_child

_RESULTS = {}


def results(fmu):
    if fmu not in _RESULTS:
        _RESULTS[fmu] = run_in_child("run_call_sequences", str(fmu))
    return _RESULTS[fmu]


@pytest.mark.parametrize("sequence", sorted(scenarios.SEQUENCES))
def test_illegal_calls_are_refused_with_a_message(fmu, sequence):
    failure = results(fmu)[sequence]
    assert failure is None, failure


def test_logging_categories_are_honoured(fmu):
    quiet = Host(fmu)
    quiet.fmu.setDebugLogging(False, [])
    quiet.init()
    n = len(quiet.messages)
    assert quiet.status("fmi2DoStep", 5.0, 0.1, 1) == fmi2Error
    assert [cat for _s, cat, _m in quiet.messages[n:]] == ["logStatusError"]  # errors always
    quiet.free()

    loud = Host(fmu, debug_logging=True)
    loud.init()
    assert any(cat == "logEvents" and "initialized" in m for _s, cat, m in loud.messages)
    loud.free()

    some = Host(fmu)
    some.fmu.setDebugLogging(True, ["logStatusWarning"])
    n = len(some.messages)
    some.init()
    assert some.messages[n:] == []
    some.fmu.setDebugLogging(True, ["logAll"])
    some.fmu.reset()
    some.init()
    assert any(cat == "logEvents" for _s, cat, _m in some.messages[n:])
    some.fmu.setDebugLogging(False, [])
    n = len(some.messages)
    some.fmu.reset()
    some.init()
    assert len(some.messages) == n
    some.free()
