"""Scenarios that may crash an FMU, run in a child process by host.run_in_child (a crash then
fails the calling test instead of killing pytest). Each takes and returns JSON-able values."""
import ctypes
import math
import random
import struct

from host import LAST_SUCCESSFUL_TIME, Host, fmi2Error, fmi2OK, fmi2Warning, reseal

ST_INSTANTIATED, ST_INIT_MODE = 1, 2


def _drive(h, n, dt=1e-3):
    inputs = [v for v in h.md.modelVariables if v.causality == "input" and v.type == "Real"]
    for k in range(n):
        for j, v in enumerate(inputs):
            h.fmu.setReal([v.valueReference], [float(v.start or 0.0) + 2.0 * math.sin((j + 1) * 3.0 * k * dt)])
        h.fmu.doStep(k * dt, dt)


def damaged_blobs_are_refused(fmu, all_fmus):
    """Bit flips anywhere, replaced bytes, truncations, extensions, a bad magic, resealed
    header edits and other models' blobs are all refused; the good blob resealed is accepted."""
    h = Host(fmu).init()
    _drive(h, 20)
    good = h.blob()
    n = len(good)
    refused = 0

    def refuse(blob, expect=None):
        nonlocal refused
        assert h.load(blob) == fmi2Error, len(blob)
        if expect:
            assert expect in h.last_error(), (expect, h.last_error())
        refused += 1

    for i in range(n):
        b = bytearray(good)
        b[i] ^= 1 << (i % 8)
        refuse(bytes(b))
    for i in range(0, n, 7):
        b = bytearray(good)
        b[i] = (b[i] + 0x5a) & 0xff
        refuse(bytes(b))
    for k in range(0, n, 3):
        refuse(good[:k])
    refuse(good + b"\0", "size mismatch")
    refuse(good + good, "size mismatch")
    refuse(b"\0" * n, "bad magic")
    for offset, value, expect in [(8, 7, "format version"), (12, 99, "state version"), (16, 1, "another model"),
                                  (24, 5, "size mismatch")]:
        b = bytearray(good)
        b[offset] ^= value
        refuse(reseal(b), expect)
    for _other_id, path in all_fmus.items():
        if path != fmu:
            o = Host(path).init()
            refuse(o.blob(), "another model")
            o.free()
    accepted = int(h.load(reseal(good)) == fmi2OK)
    h.fmu.doStep(20e-3, 1e-3)  # and continues from it
    h.free()
    return {"refused": refused, "size": n, "accepted_after_reseal": accepted}


def _finite_everywhere(h, time):
    """Names of the values an instance hands out that are not finite."""
    bad = []
    state = struct.unpack_from("<I", h.blob(), 32)[0]
    if state == ST_INSTANTIATED:
        return bad  # fmi2GetReal is not allowed before initialisation mode
    reals = [v for v in h.md.modelVariables if v.type == "Real"]
    values = (ctypes.c_double * len(reals))()
    vrs = (ctypes.c_uint * len(reals))(*[v.valueReference for v in reals])
    if h.status("fmi2GetReal", vrs, len(reals), values) == fmi2OK:
        bad += [v.name for v, x in zip(reals, values, strict=False) if not math.isfinite(x)]
    if state != ST_INIT_MODE:
        t = ctypes.c_double()
        ok = h.status("fmi2GetRealStatus", LAST_SUCCESSFUL_TIME, ctypes.byref(t)) == fmi2OK
        if ok and not math.isfinite(t.value):
            bad.append("fmi2LastSuccessfulTime")
        for k in range(5):
            n = len(h.instance.log)
            st = h.status("fmi2DoStep", t.value + k * 1e-3, 1e-3, 1)
            if st not in (fmi2OK, fmi2Warning):
                assert len(h.instance.log) > n or h.instance.log.maxlen == len(h.instance.log)
                break
            if h.status("fmi2GetReal", vrs, len(reals), values) == fmi2OK:
                bad += [f"{v.name} after step {k}" for v, x in zip(reals, values, strict=False) if not math.isfinite(x)]
    return bad


def resealed_edits_stay_finite(fmu, n, seed):
    """n random edits of a blob's payload, each resealed with a correct checksum."""
    rnd = random.Random(seed)
    h = Host(fmu).init()
    _drive(h, 100)
    good = h.blob()
    other = Host(fmu, name="other")
    specials = [math.nan, math.inf, -math.inf, 0.0, -1.0, 1.0, 1e308, -1e308, 1e13, 5e-324, 2.0 ** 63]
    accepted, non_finite = 0, []
    for i in range(n):
        b = bytearray(good)
        kind = rnd.randrange(4)
        at = rnd.randrange(32, len(b) - 8)
        if kind == 0:
            b[at] = rnd.randrange(256)
        elif kind == 1:
            b[at] ^= 1 << rnd.randrange(8)
        else:  # a double or an int written over an aligned field
            at = 32 + ((at - 32) // 8) * 8
            if kind == 2:
                struct.pack_into("<d", b, at, rnd.choice(specials) if rnd.random() < 0.7
                                 else rnd.gauss(0.0, 10.0) * 10 ** rnd.randrange(-3, 4))
            else:
                struct.pack_into("<i", b, at + 4 * rnd.randrange(2), rnd.choice([0, 1, 2, -1, 17, 2 ** 31 - 1]))
        if other.load(reseal(bytes(b))) != fmi2OK:
            continue
        accepted += 1
        bad = _finite_everywhere(other, 0.0)
        if bad:
            non_finite.append((i, bad[:3]))
    other.free()
    h.free()
    return {"tried": n, "accepted": accepted, "non_finite": non_finite[:20]}


# ------------------------------------------------------------ call sequences ---
# Each takes a fresh, only instantiated Host and raises AssertionError when the FMU does
# not refuse what it must. run_call_sequences runs them all in one child process.

VR = ctypes.c_uint * 1
R = ctypes.c_double * 1
INT = ctypes.c_int * 1


def _err(h, fname, *args, msg=None):
    st = h.status(fname, *args)
    assert st == fmi2Error, (fname, st)
    if msg is not None:
        assert msg in h.last_error(), (msg, h.messages)


def _ok(h, fname, *args):
    st = h.status(fname, *args)
    assert st == fmi2OK, (fname, st, h.messages)


def _first(h, causality, vtype="Real", variability=None):
    for v in h.md.modelVariables:
        if v.causality == causality and v.type == vtype and (variability is None or v.variability == variability):
            return v
    return None


def seq_do_step_before_initialization(h):
    _err(h, "fmi2DoStep", 0.0, 0.1, 1, msg="fmi2DoStep: illegal call sequence (called in state Instantiated")


def seq_do_step_in_initialization_mode(h):
    h.fmu.enterInitializationMode()
    _err(h, "fmi2DoStep", 0.0, 0.1, 1, msg="allowed in: StepComplete")


def seq_exit_without_enter(h):
    _err(h, "fmi2ExitInitializationMode", msg="fmi2ExitInitializationMode: illegal call sequence")


def seq_enter_twice(h):
    h.fmu.enterInitializationMode()
    _err(h, "fmi2EnterInitializationMode", msg="illegal call sequence")


def seq_setup_experiment_after_initialization(h):
    h.init()
    _err(h, "fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0, msg="illegal call sequence")


def seq_get_in_instantiated(h):
    out = _first(h, "output")
    _err(h, "fmi2GetReal", VR(out.valueReference), 1, R(), msg="fmi2GetReal: illegal call sequence")


def seq_set_fixed_parameter_after_initialization(h):
    p = _first(h, "parameter", variability="fixed")
    h.init()
    _err(h, "fmi2SetReal", VR(p.valueReference), 1, R(0.2),
         msg=f"fmi2SetReal: variable {p.name} (vr {p.valueReference}) is a fixed parameter and cannot be set "
             "after initialization")


def seq_set_integer_parameter_after_initialization(h):
    p = _first(h, "parameter", "Integer")
    h.init()
    if p is not None:
        _err(h, "fmi2SetInteger", VR(p.valueReference), 1, INT(4), msg=f"{p.name} (vr {p.valueReference}) is a fixed")


def seq_set_an_output(h):
    out = _first(h, "output")
    _err(h, "fmi2SetReal", VR(out.valueReference), 1, R(1.0),
         msg=f"variable {out.name} (vr {out.valueReference}) is an output")


def seq_unknown_value_references(h):
    _err(h, "fmi2SetReal", VR(9999), 1, R(1.0), msg="unknown value reference 9999")
    h.fmu.reset()
    h.init()
    _err(h, "fmi2GetReal", VR(1023), 1, R(), msg="unknown value reference 1023")
    h.fmu.reset()
    h.init()
    _err(h, "fmi2GetBoolean", VR(1000), 1, INT(), msg="no Boolean variable has it")
    # the one unknown reference after a known one (the get reads as it checks)
    out = _first(h, "output")
    for enter in (h.enter, h.init):   # in Initialization Mode, then stepping
        h.fmu.reset()
        enter()
        _err(h, "fmi2GetReal", (ctypes.c_uint * 3)(out.valueReference, 1023, out.valueReference), 3,
             (ctypes.c_double * 3)(), msg="unknown value reference 1023")


def seq_strings(h):
    h.init()
    _ok(h, "fmi2GetString", None, 0, None)
    _err(h, "fmi2GetString", VR(0), 1, (ctypes.c_char_p * 1)(), msg="no String variables")
    h.fmu.reset()
    _err(h, "fmi2SetString", VR(0), 1, (ctypes.c_char_p * 1)(b"x"), msg="no String variables")


def seq_a_refused_set_changes_nothing(h):
    p, out = _first(h, "parameter", variability="fixed"), _first(h, "output")
    _err(h, "fmi2SetReal", (ctypes.c_uint * 2)(p.valueReference, out.valueReference), 2,
         (ctypes.c_double * 2)(float(p.start) * 3 + 1, 1.0))
    h.fmu.reset()
    h.init()
    assert h.get(p.name) == float(p.start)


def seq_wrong_times_and_steps(h):
    for t, dt, msg in [(0.5, 0.1, "differs from the FMU's time"), (0.0, -0.1, "communicationStepSize = -0.1"),
                       (0.0, 0.0, "communicationStepSize = 0"), (0.0, math.nan, "communicationStepSize = nan"),
                       (math.inf, 0.1, "differs"), (0.0, math.inf, "communicationStepSize = inf")]:
        h.fmu.reset()
        h.init()
        _err(h, "fmi2DoStep", t, dt, 1, msg=msg)


def seq_terminate(h):
    _err(h, "fmi2Terminate", msg="illegal call sequence")
    h.fmu.reset()
    h.init()
    _ok(h, "fmi2Terminate")
    _err(h, "fmi2Terminate", msg="fmi2Terminate: illegal call")
    h.fmu.reset()
    h.init()
    h.fmu.terminate()
    _err(h, "fmi2DoStep", 0.0, 0.1, 1, msg="illegal call sequence")


def seq_cancel_step_and_derivatives(h):
    h.init()
    _err(h, "fmi2CancelStep", msg="fmi2CancelStep: illegal call sequence (called in state StepComplete; "
                                  "allowed in: none of this FMU's states)")
    h.fmu.reset()
    h.init()
    _err(h, "fmi2SetRealInputDerivatives", VR(0), 1, INT(1), R(1.0), msg="canInterpolateInputs = false")
    h.fmu.reset()
    h.init()
    _err(h, "fmi2GetRealOutputDerivatives", VR(0), 1, INT(1), R(), msg="maxOutputDerivativeOrder = 0")
    h.fmu.reset()
    h.init()
    _err(h, "fmi2GetDirectionalDerivative", VR(0), 1, VR(0), 1, R(1.0), R(), msg="providesDirectionalDerivative")
    h.fmu.reset()
    _err(h, "fmi2GetDirectionalDerivative", VR(0), 1, VR(0), 1, R(1.0), R(), msg="illegal call sequence")


def seq_unknown_log_category(h):
    _err(h, "fmi2SetDebugLogging", 1, 1, (ctypes.c_char_p * 1)(b"logNonsense"), msg='"logNonsense"')


def seq_error_state_then_reset_recovers(h):
    _err(h, "fmi2DoStep", 0.0, 0.1, 1)
    _err(h, "fmi2EnterInitializationMode", msg="called in state Error")
    _ok(h, "fmi2Reset")
    h.init()
    h.fmu.doStep(0.0, 0.1)


def seq_freed_stale_and_foreign_states(h):
    from fmpy.fmi2 import fmi2FMUstate
    h.init()
    st = h.fmu.getFMUstate()
    stale = fmi2FMUstate(st.value)
    _ok(h, "fmi2FreeFMUstate", ctypes.byref(st))
    assert st.value is None
    _ok(h, "fmi2FreeFMUstate", ctypes.byref(st))  # NULL: nothing to free
    _err(h, "fmi2FreeFMUstate", ctypes.byref(stale), msg="already freed")
    _err(h, "fmi2SetFMUstate", stale, msg="not an FMU state of this instance")
    _err(h, "fmi2SetFMUstate", None, msg="FMUstate is NULL")
    _err(h, "fmi2SerializedFMUstateSize", stale, ctypes.byref(ctypes.c_size_t()))
    _err(h, "fmi2SerializeFMUstate", stale, ctypes.create_string_buffer(4096), 4096)
    h.fmu.reset()
    h.init()
    other = Host(h.model.path, name="other")
    foreign = other.fmu.getFMUstate()
    _err(h, "fmi2SetFMUstate", foreign, msg="not an FMU state of this instance")
    other.free()


def seq_serialize_into_a_short_buffer(h):
    h.init()
    st = h.fmu.getFMUstate()
    n = ctypes.c_size_t()
    h.fmu.fmi2SerializedFMUstateSize(h.c, st, ctypes.byref(n))
    _err(h, "fmi2SerializeFMUstate", st, ctypes.create_string_buffer(n.value - 1), n.value - 1, msg="too small")


def seq_null_arrays_and_pointers(h):
    from fmpy.fmi2 import fmi2FMUstate
    h.init()
    _err(h, "fmi2GetReal", None, 1, None, msg="NULL")
    for fname, args in [("fmi2SetReal", (VR(0), 1, None)), ("fmi2GetFMUstate", (None,)), ("fmi2FreeFMUstate", (None,)),
                        ("fmi2GetStatus", (0, None)), ("fmi2GetRealStatus", (2, None))]:
        h.fmu.reset()
        h.init()
        _err(h, fname, *args)
    h.fmu.reset()
    h.init()
    st = h.fmu.getFMUstate()
    _err(h, "fmi2SerializedFMUstateSize", st, None)
    _err(h, "fmi2SerializeFMUstate", st, None, 1000)
    _err(h, "fmi2DeSerializeFMUstate", None, 100, ctypes.byref(fmi2FMUstate()))
    _err(h, "fmi2DeSerializeFMUstate", ctypes.create_string_buffer(100), 100, None)
    h.fmu.reset()
    _err(h, "fmi2SetDebugLogging", 1, 2, None)
    _ok(h, "fmi2GetReal", None, 0, None)  # nvr = 0 needs no arrays (in Error: fmi2Get* still work)
    _ok(h, "fmi2Reset")


def seq_null_and_dead_instances(h):
    from fmpy.fmi2 import fmi2FMUstate
    f = h.fmu
    for fname, args in [("fmi2DoStep", (0.0, 0.1, 1)), ("fmi2GetReal", (VR(0), 1, R())),
                        ("fmi2SetReal", (VR(0), 1, R(1.0))), ("fmi2Terminate", ()), ("fmi2Reset", ()),
                        ("fmi2EnterInitializationMode", ()), ("fmi2ExitInitializationMode", ()),
                        ("fmi2SetupExperiment", (0, 0.0, 0.0, 0, 0.0)),
                        ("fmi2GetFMUstate", (ctypes.byref(fmi2FMUstate()),)), ("fmi2CancelStep", ())]:
        fn = getattr(f, fname)
        for bogus in (None,):  # (a bogus non-NULL pointer cannot be checked without reading it)
            try:
                status = fn(bogus, *args)
            except Exception as exc:  # fmpy raises on an error status
                status = getattr(exc, "status", fmi2Error)
            assert status == fmi2Error, (fname, status)
    f.fmi2FreeInstance(None)  # nothing happens


SEQUENCES = {name[4:]: fn for name, fn in dict(globals()).items() if name.startswith("seq_")}


def run_call_sequences(fmu):
    """Every seq_* scenario on a fresh instance of fmu: name -> None (passed) or the failure."""
    out = {}
    for name, fn in SEQUENCES.items():
        h = Host(fmu, name=name)
        try:
            fn(h)
            out[name] = None
        except AssertionError as exc:
            out[name] = f"AssertionError: {exc}"
        finally:
            h.free()
    return out
