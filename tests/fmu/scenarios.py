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
    for other_id, path in all_fmus.items():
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
        bad += [v.name for v, x in zip(reals, values) if not math.isfinite(x)]
    if state != ST_INIT_MODE:
        t = ctypes.c_double()
        if h.status("fmi2GetRealStatus", LAST_SUCCESSFUL_TIME, ctypes.byref(t)) == fmi2OK and not math.isfinite(t.value):
            bad.append("fmi2LastSuccessfulTime")
        for k in range(5):
            n = len(h.instance.log)
            st = h.status("fmi2DoStep", t.value + k * 1e-3, 1e-3, 1)
            if st not in (fmi2OK, fmi2Warning):
                assert len(h.instance.log) > n or h.instance.log.maxlen == len(h.instance.log)
                break
            if h.status("fmi2GetReal", vrs, len(reals), values) == fmi2OK:
                bad += [f"{v.name} after step {k}" for v, x in zip(reals, values) if not math.isfinite(x)]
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
