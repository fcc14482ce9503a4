"""AspiController's monitors through the FMI (issue 18): the chatter of the command
(outputs chatter and dvRms, a warning once per episode; the measure itself:
tests/test_chatter.py) and the step-limit check on every new step size."""
import numpy as np
import pytest
from controller_loop import CTRL, run_loop, sign_change_fraction, sine
from host import Host, fmi2OK

PAPER = sine(5.0, 1.0)
SENSOR = {"sensorResolution": 0.03553, "noiseStd": 0.01, "seed": 1}


def chatter_warnings(r):
    return [w for w in r["warnings"] if "chatter" in w]


def limit_warnings(r):
    return [w for w in r["warnings"] if "step limit" in w]


def after(r, name, t0=1.0):
    return r[name][r["t"] >= t0]


@pytest.mark.parametrize("tau,h", [(0.04, 0.004), (0.02, 0.004)])
def test_a_loop_on_an_actuator_faster_than_tau_model_does_not_chatter_silently(fmus, tau, h):
    """tauModel = 0.1 s on a faster actuator (issue 18, measurement 1): either the command
    does not alternate (dv changes sign on <= 5 % of the steps after 1 s) or chatter
    reaches 0.3 and one warning names the oscillation, its causes and the remedies, while
    fmi2DoStep still returns fmi2OK."""
    r = run_loop(fmus, h, 20.0, *PAPER, act={"tau": tau, "x0": 1.8})
    assert r["statuses"] == []
    if sign_change_fraction(r["v"], r["t"]) <= 0.05:
        return
    assert np.max(after(r, "chatter")) >= 0.3
    warned = chatter_warnings(r)
    assert len(warned) == 1, warned  # one episode: the cycle persists
    assert "oscillates" in warned[0] and f"h = {h:g} s" in warned[0] and "tauModel = 0.1 s" in warned[0]
    assert "smaller step" in warned[0] and "set tauMin" in warned[0]
    # the warning comes at the first sample with chatter >= 0.3 after the warm-up of the
    # averages (the command of sample k is the monitor's (k+1)-th; 512 steps averaged)
    t_warn = float(warned[0].split("at t = ")[1].split()[0])
    warm = r["t"] >= 514 * h - 0.5 * h
    first = r["t"][warm & (r["chatter"] >= 0.3)][0]
    assert t_warn == pytest.approx(first, abs=0.5 * h)
    # dvRms: the rms of dv per step over the last 512 steps
    dv = np.diff(r["v"])[-512:]
    assert r["dvRms"][-1] == pytest.approx(np.sqrt(np.mean(dv * dv)), rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("sensor", [False, True], ids=["ideal", "sensor"])
def test_the_papers_run_is_quiet(fmus, sensor):
    """The paper's run at 1 kHz, ideal and with the paper's sensor (35.53 nm quantisation,
    0.01 um noise): no chatter and no step-limit warning, chatter below 0.3 after 1 s,
    although with the sensor dv changes sign on almost half of the steps."""
    act = dict({"x0": 1.8}, **(SENSOR if sensor else {}))
    r = run_loop(fmus, 1e-3, 45.0, *PAPER, act=act)
    assert not chatter_warnings(r) and not limit_warnings(r), r["warnings"]
    assert np.max(after(r, "chatter")) < 0.3
    if sensor:
        assert sign_change_fraction(r["v"], r["t"]) > 0.3  # what a sign count would flag
        # the noise still moves the command (the measurement filter of
        # docs/timescale.md §8 brings its rms from about 0.4 A to below 0.1 A per step)
        assert 0.02 < np.median(after(r, "dvRms")) < 2.0
    else:
        assert np.max(after(r, "chatter")) < 0.05


def controller(fmus, tau_model):
    return Host(fmus[CTRL]).init(tauModel=tau_model, x=1.8, xd=0.0, dxd=5.0)


def steps(host, t, h, n):
    """n steps of size h from t; the warnings logged meanwhile and the new t."""
    before = len(host.messages)
    for _ in range(n):
        assert host.status("fmi2DoStep", t, h, 1) == fmi2OK
        t += h
    return [m for _s, _c, m in host.messages[before:] if "step limit" in m], t


def test_the_step_limit_is_checked_on_every_new_step_size(fmus):
    """tauModel = 1 ms (stepLimit = 0.127 ms): 1e-4 s steps are quiet; the change to 5e-4 s
    is warned at once, at the step where it happens; the same size again is not; back to
    1e-4 s is quiet, and 5e-4 s after that is a new size again."""
    c = controller(fmus, 1e-3)
    try:
        limit = c.get("stepLimit")
        assert 1e-4 < limit < 5e-4
        warned, t = steps(c, 0.0, 1e-4, 20)
        assert warned == []
        t_change = t
        warned, t = steps(c, t, 5e-4, 10)
        assert len(warned) == 1 and "h = 0.0005 s" in warned[0] and f"at t = {t_change:g}" in warned[0]
        assert f"step limit {limit:g} s" in warned[0]
        warned, t = steps(c, t, 1e-4, 5)
        assert warned == []
        warned, t = steps(c, t, 5e-4, 3)
        assert len(warned) == 1
    finally:
        c.free()


def test_rounding_in_the_step_size_is_not_a_new_size(fmus):
    """A master computing h as t_k+1 - t_k: sizes within 1e-6 relative are the size checked."""
    c = controller(fmus, 1e-3)
    try:
        t, warned = 0.0, []
        for k in range(50):
            h = 5e-4 * (1.0 + (-1) ** k * 1e-12 * k)
            w, t = steps(c, t, h, 1)
            warned += w
        assert len(warned) == 1
        w, t = steps(c, t, 5e-4 * (1 + 1e-3), 1)  # a real change above the limit
        assert len(w) == 1
    finally:
        c.free()


def test_mode_0_has_no_step_limit_and_its_command_no_chatter(fmus):
    """The compensator alone is not a loop: no step-limit warning whatever h, and a smooth
    reference gives a smooth command."""
    r = run_loop(fmus, 5e-3, 8.0, *PAPER, ctrl={"mode": 0, "tauModel": 1e-3}, act={"tau": 1e-3})
    assert r["warnings"] == []
    assert np.max(r["chatter"]) < 0.01 and np.max(r["dvRms"]) > 0.0
