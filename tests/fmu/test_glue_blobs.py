"""FMU states and their serialized blobs (the shared glue, fmi2_glue_state.c), for every FMU:
bit-identical save/restore, the documented layout, refusal of damaged blobs, and -- issue 14's
defect 2 -- one crafted blob per invariant of docs/fmu-state.md, resealed with a correct
checksum, each refused naming what is wrong."""
import ctypes
import math
import struct
from pathlib import Path

import layout
import pytest
from aspifmu.fmubuild import model_table
from host import Host, fmi2Error, fmi2OK, fnv1a, reseal, run_in_child


def drive(h, k0, k1, dt=1e-3):
    """Steps k0..k1-1 with inputs moving around their start values; the outputs after each."""
    inputs = [v for v in h.md.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v.valueReference for v in h.md.modelVariables if v.causality == "output" and v.type == "Real"]
    out = []
    for k in range(k0, k1):
        t = k * dt
        for j, v in enumerate(inputs):
            h.fmu.setReal([v.valueReference], [float(v.start or 0.0) + 2.0 * math.sin((j + 1) * 3.0 * t)])
        h.fmu.doStep(t, dt)
        out.append(tuple(h.fmu.getReal(outputs)))
    return out


def stepped(fmu, n=300, **start):
    """An initialised instance after n steps of drive()."""
    h = Host(fmu).init(**start)
    drive(h, 0, n)
    return h


def test_state_round_trip_and_serialization_are_bit_identical(fmu):
    h = stepped(fmu)
    state = h.fmu.getFMUstate()
    blob = h.fmu.serializeFMUstate(state)
    tail = drive(h, 300, 600)
    h.fmu.setFMUstate(state)
    assert drive(h, 300, 600) == tail
    fresh = Host(fmu, name="fresh")  # only instantiated, other start values
    st2 = fresh.fmu.deSerializeFMUstate(blob)
    fresh.fmu.setFMUstate(st2)
    assert drive(fresh, 300, 600) == tail
    assert fresh.fmu.serializeFMUstate(st2) == blob
    h.free(), fresh.free()


def test_get_fmu_state_reuses_the_given_state(fmu):
    h = stepped(fmu, 10)
    st = h.fmu.getFMUstate()
    first = st.value
    drive(h, 10, 11)
    after = h.blob()
    h.fmu.fmi2GetFMUstate(h.c, ctypes.byref(st))  # overwrite in place
    assert st.value == first
    drive(h, 11, 20)
    h.fmu.setFMUstate(st)
    assert h.blob() == after
    h.free()


def test_blob_layout_is_the_documented_one(fmu):
    h = stepped(fmu, 5)
    blob = h.blob()
    h.free()
    assert blob[:8] == b"ASPIFMUS"
    version, _state_version, _model_hash, payload = struct.unpack_from("<IIQQ", blob, 8)
    assert version == 2 and len(blob) == 32 + payload + 8
    assert struct.unpack_from("<Q", blob, 32 + payload)[0] == fnv1a(blob[:32 + payload])
    state, status, time, last, start, stop, stop_defined, initialized = struct.unpack_from("<IIddddII", blob, 32)
    assert (state, status, time, last, start, stop_defined, initialized) == (4, 0, 5e-3, 5e-3, 0.0, 0, 1)
    doc = (Path(__file__).resolve().parents[2] / "docs" / "fmu-state.md").read_text()
    assert "| 32 | 48 | glue part: machine state (u32), status of the last step (u32), time, last successful " \
           "time, start time, stop time (f64 each), stop time defined (u32), initialized (u32) |" in doc


def test_damaged_truncated_and_foreign_blobs_are_refused(fmu, fmus):
    out = run_in_child("damaged_blobs_are_refused", str(fmu), {k: str(v) for k, v in fmus.items()})
    assert out["refused"] > out["size"] * 1.4 and out["accepted_after_reseal"] == 1, out  # every flip, more


# ---------------------------------------------------------------- glue invariants ---

def put(blob, field, value):
    offset, fmt = layout.GLUE[field]
    b = bytearray(blob)
    struct.pack_into(fmt, b, offset, value)
    return bytes(b)


GLUE_CASES = {  # invariant: (edits of the glue part, the words the refusal must contain)
    "G1 two states": ({"state": 4 | 8}, "machine state is not one state"),
    "G1 no state": ({"state": 0}, "machine state is not one state"),
    "G1 unknown state": ({"state": 32}, "machine state is not one state"),
    "G2 last status Discard": ({"last_step_status": 2}, "last step status"),
    "G2 last status Pending": ({"last_step_status": 5}, "last step status"),
    "G3 initialized 2": ({"initialized": 2}, "flag is not 0 or 1"),
    "G3 stop defined 7": ({"stop_defined": 7}, "flag is not 0 or 1"),
    "G4 StepComplete, not initialized": ({"initialized": 0}, "initialized flag contradicts the machine state"),
    "G4 Instantiated, initialized": ({"state": 1}, "initialized flag contradicts the machine state"),
    "G5 time nan": ({"time": math.nan, "last_successful": math.nan}, "a time is not finite"),
    "G5 time inf": ({"time": math.inf, "last_successful": math.inf}, "a time is not finite"),
    "G5 start time -inf": ({"start_time": -math.inf}, "a time is not finite"),
    "G5 stop time nan": ({"stop_time": math.nan}, "a time is not finite"),
    "G6 last successful time differs": ({"last_successful": 1.0}, "times are not ordered"),
    "G6 time before the start": ({"start_time": 1.0}, "times are not ordered"),
    "G8 time beyond the stop": ({"stop_defined": 1, "stop_time": 1e-3}, "beyond the stop time"),
    "G8 stop before the start": ({"stop_defined": 1, "stop_time": -1.0}, "beyond the stop time"),
    "G8 stop time without a stop": ({"stop_time": 10.0}, "beyond the stop time"),
}


@pytest.mark.parametrize("case", list(GLUE_CASES))
def test_crafted_glue_part_is_refused(fmu, case):
    edits, words = GLUE_CASES[case]
    h = stepped(fmu, 5)
    blob = h.blob()
    for field, value in edits.items():
        blob = put(blob, field, value)
    other = Host(fmu, name="other")
    assert other.load(reseal(blob)) == fmi2Error
    assert "inconsistent glue state in the blob: " in other.last_error() and words in other.last_error(), \
        other.messages
    assert other.load(h.blob()) == fmi2OK  # the instance took nothing from the refused blob
    h.free(), other.free()


def test_crafted_uninitialized_glue_part_is_refused(fmu):
    """G7: before initialisation the time cannot have moved."""
    h = Host(fmu)
    h.fmu.setupExperiment(startTime=2.0)
    blob = h.blob()
    assert h.load(blob) == fmi2OK
    for edits in ({"time": 3.0, "last_successful": 3.0}, {"last_step_status": 1}):
        crafted = blob
        for field, value in edits.items():
            crafted = put(crafted, field, value)
        assert h.load(reseal(crafted)) == fmi2Error
        assert "moved before initialization" in h.last_error()
    h.free()


def test_a_non_finite_or_non_boolean_variable_is_refused(fmu):
    """V1 and V2, through the variable table's offsets (any FMU)."""
    h = stepped(fmu, 5)
    blob = h.blob()
    info = model_table(h.model.identifier)
    tried = 0
    for v in info.variables:
        if v.type == "Integer":
            continue
        for bad in ([math.nan, math.inf, -math.inf] if v.type == "Real" else [2, -1]):
            b = bytearray(blob)
            struct.pack_into("<d" if v.type == "Real" else "<i", b, layout.DATA_START + v.offset, bad)
            assert h.load(reseal(bytes(b))) == fmi2Error, (v.name, bad)
            assert f"variable {v.name} (vr {v.vr}) holds" in h.last_error()
            tried += 1
    assert tried > 10
    h.free()


# --------------------------------------------------------------- model invariants ---

def edit(model_id, blob, change):
    data = layout.data_of(model_id, blob)
    change(data)
    return reseal(layout.with_data(blob, data))


def _set(path, value):
    def change(d):
        *parents, last = path.split(".")
        obj = d
        for p in parents:
            obj = getattr(obj, p)
        name, _, index = last.partition("[")
        if index:
            getattr(obj, name)[int(index[:-1])] = value
        else:
            setattr(obj, name, value)
    return change


ACTUATOR_CASES = {  # invariant: (blob edit, words of the refusal)
    "A1 p0 < 0": (_set("prm.p0", -1.0), "p0 = -1"),
    "A1 nPlay beyond capacity": (_set("prm.nPlay", 17), "nPlay = 17"),
    "A1 nShift < 0": (_set("prm.nShift", -3), "nShift = -3"),
    "A1 unsorted thresholds": (_set("prm.r[3]", 0.5), "r[4] = 0.5"),
    "A1 tau = 0": (_set("tau", 0.0), "tau = 0"),
    "A1 noiseStd beyond its limit": (_set("noiseStd", 1e300), "noiseStd = 1e+300"),
    "A2 play memory out of reach": (lambda d: setattr(d.mem, "w", (ctypes.c_double * 16)(*([d.mem.v + 5.0] * 16))),
                                    "play memory w[1]"),
    "A2 shift memory off its fixed point": (lambda d: d.mem.s.__setitem__(0, d.mem.s[0] + 3.0), "shift memory s[1]"),
    "A2 unused play slot": (_set("mem.w[12]", 1.0), "play memory w[13]"),
    "A2 last input beyond the limit": (_set("mem.v", 1e13), "last committed input v"),
    "A2 a cache the actuator never fills": (_set("mem.u", 1.0), "unused cache"),
    "A3 u is not Pi[v]": (lambda d: setattr(d, "u", d.u + 1e-9), "is not Pi"),
    "A4 x is no measurement": (lambda d: setattr(d, "x", d.x_true + 1.0), "not a measurement"),
    "A4 true displacement nan": (_set("x_true", math.nan), "not a measurement"),
    "A5 foreign noise key": (lambda d: setattr(d.rng, "key", d.rng.key ^ 1), "its key is not that of the seed"),
    "A5 odd draw count": (lambda d: setattr(d.rng, "counter", d.rng.counter + 1), "odd number"),
    "A5 draws without noise": (lambda d: (setattr(d, "noiseStd", 0.0), setattr(d, "x", d.x_true)),
                               "drew samples although noiseStd = 0"),
    "A6 cached coefficients": (lambda d: setattr(d.zoh, "decay", d.zoh.decay * (1 + 1e-15)),
                               "cached step coefficients"),
}

CONTROLLER_CASES = {
    "C1 rhoInf = 0": (_set("ppc.rhoInf", 0.0), "rhoInf = 0"),
    "C1 mode 5": (_set("mode", 5), "mode = 5"),
    "C1 unsorted thresholds": (_set("est.r[6]", 0.1), "r[7] = 0.1"),
    "C1 nPlay beyond capacity": (_set("est.nPlay", 1000), "nPlay = 1000"),
    "C2 play memory out of reach": (lambda d: d.mem.w.__setitem__(2, d.mem.v + 50.0), "play memory w[3]"),
    "C2 unused shift slot": (_set("mem.s[6]", 0.25), "shift memory s[7]"),
    "C2 cached slope off by one ulp": (lambda d: setattr(d.mem, "slope", d.mem.slope * (1 + 2.2e-16)),
                                      "cached value and slope"),
    "C2 cached value": (lambda d: setattr(d.mem, "u", d.mem.u + 1e-9), "cached value and slope"),
    "C2 cache flag 2": (_set("mem.cached", 2), "cached value and slope"),
    "C3 zetaHat above zetaMax": (lambda d: setattr(d.st, "zetaHat", d.ppc.zetaMax * 2), "zetaHat = "),
    "C3 DHat < 0": (_set("st.DHat", -1.0), "DHat = "),
    "C3 aHat beyond the limit": (_set("st.aHat", 2e12), "aHat = "),
    "C4 funnelResets < 0": (_set("st.funnelResets", -1), "funnelResets = -1"),
    "C4 saturated 2": (_set("st.saturated", 2), "saturated = 2"),
    "C4 re-initialised rho0 below rhoInf": (_set("st.rho0", 0.01), "rho = 0.01"),
    "C4 effective gains not those of tauModel": (_set("eff.k1", 1.0), "k1Eff = 1"),
    "C5 start time of the funnel": (_set("t0", 5.0), "performance function starts at 5"),
    "C6 v beyond vMax": (lambda d: setattr(d, "v", d.ppc.vMax + 1.0), "outside [vMin, vMax]"),
    "C6 rho below rhoInf": (lambda d: setattr(d, "rho", d.ppc.rhoInf / 2), "not a funnel"),
    "C6 funnel bounds": (lambda d: setattr(d, "funnelUp", d.funnelUp * 2), "not a funnel"),
    "C6 zetaHat output": (lambda d: setattr(d, "zetaHat", -1.0), "outputs zetaHat"),
    "C6 inverseEvaluations": (_set("inverseEvaluations", 65), "inverseEvaluations = 65"),
    "C4 step size checked < 0": (_set("st.hChecked", -1e-3), "step size last checked"),
    "C9 chatter average < 0": (_set("mon.second", -1.0), "chatter: averages"),
    "C9 chatter average beyond the range": (lambda d: setattr(d.mon, "lagTwo", 4 * 12.0 ** 2 * d.mon.weight * 1.01),
                                            "chatter: averages"),
    "C9 chatter weight": (lambda d: setattr(d.mon, "weight", 0.0), "average weight 0"),
    "C9 chatter episode before the warm-up": (
        lambda d: (setattr(d.mon, "chattering", 1), setattr(d.mon, "episodes", 1)), "before the warm-up"),
    "C9 chatter episode not counted": (_set("mon.chattering", 1), "episode flag 1 and count 0"),
    "C9 chatter output": (_set("chatter", 0.5), "not those of the monitor"),
    "C9 dvRms output": (lambda d: setattr(d, "dvRms", d.dvRms + 1e-3), "not those of the monitor"),
    "C9 monitor's last command is not v": (lambda d: setattr(d.mon, "vLast", d.v - 1e-9), "not those of the monitor"),
}

MODEL_CASES = [("AspiActuator", c) for c in ACTUATOR_CASES] + [("AspiController", c) for c in CONTROLLER_CASES]


def model_blob(fmus, model_id):
    start = {"noiseStd": 0.02, "sensorResolution": 0.01, "seed": 3} if model_id == "AspiActuator" else {"x": 1.8}
    h = stepped(fmus[model_id], 200, **start)
    return h, h.blob()


@pytest.mark.parametrize("model_id", list(layout.MIRRORS))
def test_the_layout_mirror_is_the_compiled_struct(fmus, model_id):
    h = Host(fmus[model_id])
    layout.check(model_id, model_table(model_id))
    h.free()


@pytest.mark.parametrize("model_id,case", MODEL_CASES, ids=[f"{m}-{c}" for m, c in MODEL_CASES])
def test_crafted_model_state_is_refused(fmus, model_id, case):
    change, words = (ACTUATOR_CASES if model_id == "AspiActuator" else CONTROLLER_CASES)[case]
    h, blob = model_blob(fmus, model_id)
    assert h.load(reseal(blob)) == fmi2OK  # the untouched blob, resealed, is accepted
    assert h.load(edit(model_id, blob, change)) == fmi2Error
    assert "inconsistent model state in the blob" in h.last_error() and words in h.last_error(), h.messages
    h.free()


def test_mode0_estimates_cannot_move(fmus):
    h = stepped(fmus["AspiController"], 50, mode=0, x=1.8)
    blob = h.blob()
    assert h.load(edit("AspiController", blob, _set("st.aHat", 0.5))) == fmi2Error
    assert "mode = 0 (no adaptation) but the estimates moved" in h.last_error()
    h.free()


MODE2_CASES = {  # C7, on a blob of mode 2: (blob edit, words of the refusal)
    "integral beyond the limit": (_set("pi.integral", 2e12), "piIntegral = 2e+12"),
    "gains not those of the step": (lambda d: setattr(d.pi.gains, "kp", d.pi.gains.kp * (1 + 1e-15)),
                                    "not the gains of tauModel"),
    "step of the gains < 0": (_set("pi.gains.h", -1e-3), "the step -0.001 the gains are for"),
    "estimates moved": (_set("st.zetaHat", 0.2), "mode = 2 (no adaptation) but the estimates moved"),
    "an integral in mode 1": (lambda d: (setattr(d, "mode", 1), setattr(d.pi, "integral", 0.5)),
                              "mode = 1 but the PI's integral"),
}


@pytest.mark.parametrize("case", list(MODE2_CASES))
def test_crafted_mode2_state_is_refused(fmus, case):
    change, words = MODE2_CASES[case]
    h = stepped(fmus["AspiController"], 200, mode=2, x=1.8)
    blob = h.blob()
    assert layout.data_of("AspiController", blob).pi.integral != 0.0  # the integral did work
    assert h.load(reseal(blob)) == fmi2OK
    assert h.load(edit("AspiController", blob, change)) == fmi2Error
    assert "inconsistent model state in the blob" in h.last_error() and words in h.last_error(), h.messages
    h.free()


@pytest.mark.parametrize("model_id", list(layout.MIRRORS))
def test_no_resealed_blob_hands_out_a_non_finite_value(fmus, model_id):
    """Random edits of the payload (bytes, doubles, bit flips), each resealed: an accepted one
    never hands out a non-finite value -- through fmi2GetReal of any variable,
    fmi2LastSuccessfulTime, or the outputs of the steps that follow."""
    out = run_in_child("resealed_edits_stay_finite", str(fmus[model_id]), 4000, 11)
    assert out["tried"] == 4000 and out["non_finite"] == [], out
    assert out["accepted"] >= 50, out  # harmless edits (e.g. of an unused slot's weight) pass
    print(f"\n{model_id}: {out['accepted']} of 4000 resealed edits accepted, all finite afterwards")
