"""ctypes mirrors of the model data structs of fmu_src/<Id>/model.c, for crafting FMU-state
blobs field by field (tests/fmu/test_glue_blobs.py). ``check(model_id, info)`` holds a mirror
to the compiled table: same size, and every variable at the offset the C compiler gave it,
so a change of a struct fails here with a message instead of crafting wrong blobs."""
import ctypes
import re
from ctypes import c_double, c_int, c_uint64

__all__ = ["MIRRORS", "GLUE", "check", "data_of", "with_data"]

D16, D8 = c_double * 16, c_double * 8


class AspiParams(ctypes.Structure):
    _fields_ = [("nPlay", c_int), ("nShift", c_int), ("p0", c_double), ("p", D16), ("r", D16), ("q", D8),
                ("c", D8), ("g1", c_double), ("g2", c_double), ("R1", c_double)]


class AspiMemory(ctypes.Structure):
    _fields_ = [("w", D16), ("s", D8), ("v", c_double), ("u", c_double), ("slope", c_double), ("cached", c_int)]


class SensorRng(ctypes.Structure):
    _fields_ = [("key", c_uint64), ("counter", c_uint64)]


class FirstOrderStep(ctypes.Structure):
    _fields_ = [("decay", c_double), ("gain", c_double)]


class ActuatorData(ctypes.Structure):
    _fields_ = [("prm", AspiParams), ("tau", c_double), ("x0", c_double), ("sensorResolution", c_double),
                ("noiseStd", c_double), ("seed", c_int), ("v", c_double), ("x", c_double), ("u", c_double),
                ("x_true", c_double), ("mem", AspiMemory), ("rng", SensorRng), ("zoh_h", c_double),
                ("zoh", FirstOrderStep)]


PPC_FIELDS = ["tauModel", "k1", "etaZeta", "GammaA", "etaD", "rho0", "rhoInf", "lambda", "Mlow", "Mup",
              "zeta0", "a0", "D0",
              "zetaMin", "zetaMax", "DMax", "satWidth", "vMin", "vMax", "tauMin", "filterTau"]


class PpcParams(ctypes.Structure):
    _fields_ = [(name, c_double) for name in PPC_FIELDS]


class PpcState(ctypes.Structure):
    _fields_ = [("aHat", c_double), ("zetaHat", c_double), ("DHat", c_double), ("rho0", c_double),
                ("tReset", c_double), ("funnelResets", c_int), ("lastCut", c_double), ("saturated", c_int),
                ("saturations", c_int), ("hChecked", c_double), ("xFilt", c_double),
                ("uFilt", c_double), ("tFilt", c_double), ("filtered", c_int)]


class ChatterMonitor(ctypes.Structure):
    _fields_ = [(n, c_double) for n in ("vLast", "dv1", "dv2", "twoStep", "second", "lagTwo", "weight")] + \
        [("samples", c_int), ("chattering", c_int), ("episodes", c_int)]


class PiGains(ctypes.Structure):
    _fields_ = [(name, c_double) for name in ("h", "kp", "ki", "tauFf")]


class PiState(ctypes.Structure):
    _fields_ = [("integral", c_double), ("gains", PiGains)]


class ControllerData(ctypes.Structure):
    _fields_ = [("est", AspiParams), ("ppc", PpcParams), ("mode", c_int), ("piSpeed", c_double)] + \
        [(n, c_double) for n in ("x", "xd", "dxd", "v", "ud", "e", "rho", "funnelLow", "funnelUp", "z1",
                                 "zetaHat", "aHat", "DHat", "inverseResidual", "zetaCap", "xHat", "stepLimit",
                                 "stepLimitDelayed", "chatter", "dvRms")] + \
        [("inFunnel", c_int), ("saturated", c_int), ("funnelResets", c_int), ("inverseEvaluations", c_int),
         ("eff", PpcParams), ("mem", AspiMemory), ("st", PpcState), ("pi", PiState), ("mon", ChatterMonitor),
         ("t0", c_double)]


# the mode 2 outputs that are fields of the PI's state
PI_OUTPUTS = {"piIntegral": "pi.integral", "piKp": "pi.gains.kp", "piKi": "pi.gains.ki"}


class ReferenceData(ctypes.Structure):
    _fields_ = [("kind", c_int), ("nSteps", c_int), ("amplitude", c_double), ("omega", c_double),
                ("phase", c_double), ("offset", c_double), ("stepTime", D8), ("stepLevel", D8), ("xd", c_double),
                ("dxd", c_double)]


MIRRORS = {"AspiActuator": (ActuatorData, "prm"), "AspiController": (ControllerData, "est"),
           "AspiReference": (ReferenceData, None)}

# offsets of the glue part's fields in a blob (docs/fmu-state.md)
GLUE = {"state": (32, "<I"), "last_step_status": (36, "<I"), "time": (40, "<d"), "last_successful": (48, "<d"),
        "start_time": (56, "<d"), "stop_time": (64, "<d"), "stop_defined": (72, "<I"), "initialized": (76, "<I")}
DATA_START = 80


def _offset(struct, path):
    """Byte offset of a dotted field path with optional [index], e.g. 'prm.p[2]'."""
    offset, typ = 0, struct
    for part in path.split("."):
        m = re.fullmatch(r"(\w+)(?:\[(\d+)\])?", part)
        field = getattr(typ, m.group(1))
        offset += field.offset
        typ = dict(typ._fields_)[m.group(1)]
        if m.group(2) is not None:
            offset += int(m.group(2)) * ctypes.sizeof(typ._type_)
            typ = typ._type_
    return offset


def field_path(model_id, name):
    """The data struct field of an FMU variable."""
    _struct, params = MIRRORS[model_id]
    m = re.fullmatch(r"(\w+)\[(\d+)\]", name)
    if m and params is None:
        return f"{m.group(1)}[{int(m.group(2)) - 1}]"  # an array of the model's own (1-based names)
    m = re.fullmatch(r"(\w)\[(\d+)\]", name)
    if m:
        return f"{params}.{m.group(1)}[{int(m.group(2)) - 1}]"
    if name in ("p0", "nPlay", "nShift", "g1", "g2", "R1"):
        return f"{params}.{name}"
    if model_id == "AspiController" and name in PPC_FIELDS:
        return f"ppc.{name}"
    if model_id == "AspiController" and name in PI_OUTPUTS:
        return PI_OUTPUTS[name]
    if model_id == "AspiController" and name.endswith("Eff") and name[:-3] in PPC_FIELDS:
        return f"eff.{name[:-3]}"  # the effective value of a scaled parameter
    return name


def check(model_id, info):
    """Asserts that the mirror matches the compiled table (fmubuild.read_model's info)."""
    struct, _ = MIRRORS[model_id]
    assert ctypes.sizeof(struct) == info.data_size, (
        f"tests/fmu/layout.py: the mirror of {model_id}'s data struct has {ctypes.sizeof(struct)} bytes, "
        f"the compiled one {info.data_size}: update the mirror to fmu_src/{model_id}/model.c")
    for v in info.variables:
        assert _offset(struct, field_path(model_id, v.name)) == v.offset, (model_id, v.name)


def data_of(model_id, blob):
    """The model data struct of a blob (a copy)."""
    struct, _ = MIRRORS[model_id]
    return struct.from_buffer_copy(blob[DATA_START:DATA_START + ctypes.sizeof(struct)])


def with_data(blob, data):
    """The blob with its model data replaced (checksum not yet recomputed)."""
    raw = bytes(data)
    return blob[:DATA_START] + raw + blob[DATA_START + len(raw):]
