"""AspiController after a funnel exit and at the current limits (issue 9, items 2 and 3):
re-initialisation of the performance function, funnelResets, inFunnel as the current state,
the saturated flag, anti-windup, one warning per episode, no chatter, and the warning policy
(logStatusWarning, fmi2DoStep returns fmi2OK)."""
import numpy as np
import pytest
from controller_loop import run_loop

PLATEAU = 5.0
LEVELS = [0.0, 3.0, -3.0, 3.0, -3.0]  # jumps of 3 and 6 um


def steps(t):
    return np.asarray(LEVELS)[np.minimum((np.asarray(t) / PLATEAU).astype(int), len(LEVELS) - 1)]


@pytest.fixture(scope="module")
def step_run(fmus):
    return run_loop(fmus, 1e-3, PLATEAU * len(LEVELS), steps, lambda t: 0.0 * t,
                    act={"tau": 0.1, "x0": 0.0})


def test_reference_steps_recover_with_one_reinitialisation_each(step_run):
    """tau = 0.1 s, h = 1e-3, x(0) = 0, xd = 0 until 5 s then +3, -3, +3, -3 um for 5 s each,
    dxd = 0: from 1 s after each step to the next |e| <= 0.1 um at every sample, and exactly
    one re-initialisation per step."""
    r = step_run
    t, e = r["t"], r["x"] - r["xd"]
    for k in range(1, len(LEVELS)):
        window = (t >= k * PLATEAU + 1.0) & (t < (k + 1) * PLATEAU)
        worst = float(np.max(np.abs(e[window])))
        print(f"step {k} ({LEVELS[k - 1]:+g} -> {LEVELS[k]:+g} um): max|e| from 1 s after it = {worst:.3g} um")
        assert worst <= 0.1, k
    assert r["funnelResets"] == 4
    # inFunnel is the current state: false exactly at the four samples of re-initialisation,
    # one just at each step
    out = np.flatnonzero(~r["inFunnel"])
    assert len(out) == 4
    np.testing.assert_allclose(t[out], PLATEAU * np.arange(1, 5), atol=1e-9)
    # after each re-initialisation the error is strictly inside the (new) funnel
    assert np.all((r["funnelLow"] < e) & (e < r["funnelUp"]))


def test_reinitialisation_warns_once_per_exit_and_returns_ok(step_run):
    r = step_run
    exits = [w for w in r["warnings"] if w.startswith("fmi2DoStep: inFunnel")]
    assert len(exits) == 4
    assert r["statuses"] == []  # every fmi2DoStep returned fmi2OK
    assert r["warning_categories"] == {"logStatusWarning"}


def test_reinitialised_funnel_starts_from_the_error(step_run):
    """rho restarts at |e| / (0.5 M) at the exit sample (the error at half the half-width)
    and decays with lambda = 1 /s towards rhoInf = 0.07 um."""
    r = step_run
    t = r["t"]
    rho = r["funnelUp"] / 10.0
    for k in range(1, 5):
        i = int(round(k * PLATEAU / 1e-3))
        e = r["x"][i] - r["xd"][i]
        assert rho[i] == pytest.approx(abs(e) / 5.0, rel=1e-12)
        j = i + 1000
        assert rho[j] == pytest.approx((abs(e) / 5.0 - 0.07) * np.exp(-(t[j] - t[i])) + 0.07, rel=1e-9)


def test_serialized_state_carries_the_recovery_state(fmus, step_run):
    """Saved in the middle of the second plateau (after one re-initialisation, the funnel
    restarted and a saturation episode behind it) and loaded into fresh instances, the run
    continues bit-identically: the reset count, the re-initialised funnel, the episode flag
    and the estimates are part of the FMU state."""
    k = int(round(7.0 / 1e-3))
    kw = dict(act={"tau": 0.1, "x0": 0.0})
    saving = run_loop(fmus, 1e-3, PLATEAU * len(LEVELS), steps, lambda t: 0.0 * t, save_at=k, **kw)
    assert saving["saved"] is not None
    revived = run_loop(fmus, 1e-3, PLATEAU * len(LEVELS), steps, lambda t: 0.0 * t,
                       resume=saving["saved"], **kw)
    for name in ("x", "v", "e", "funnelLow", "funnelUp", "ud", "zetaHat", "inFunnel", "saturated"):
        np.testing.assert_array_equal(revived[name], step_run[name][k:], err_msg=name)
        np.testing.assert_array_equal(saving[name], step_run[name], err_msg=name)
    assert revived["funnelResets"] == 4
    # the saved stretch holds what the state must carry: a re-initialised funnel (rho far
    # from the original one) and three more resets and saturation episodes after it
    assert step_run["funnelUp"][k] > 10 * ((1.0 - 0.07) * np.exp(-7.0) + 0.07)
    assert np.any(step_run["saturated"][k:]) and not step_run["saturated"][k]


def fast_sine(fmus, v_max, T=20.0):
    xd = (lambda t: 10 * np.sin(2 * np.pi * t)), (lambda t: 20 * np.pi * np.cos(2 * np.pi * t))
    return run_loop(fmus, 1e-3, T, *xd, ctrl={"vMax": v_max}, act={"tau": 0.1, "x0": 1.8})


def episodes(flag):
    """(start, stop) index pairs of the runs of True."""
    d = np.diff(np.concatenate([[0], flag.astype(int), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=False))


@pytest.mark.parametrize("v_max", [6.0, 5.0])
def test_saturation_is_flagged_warned_once_per_episode_without_chatter(fmus, v_max):
    """xd = 10 sin 2 pi t um, tau = 0.1 s, h = 1e-3: saturated is true at every sample cut at
    a limit and through the episode (cut samples less than tauModel apart), one warning per
    episode, and after the first second |dv| > 0.5 A on at most 0.5 % of the samples (a
    smooth 6 A, 1 Hz command moves about 0.04 A per step). vMax = 6 A is the issue's case;
    5 A puts the peaks out of reach."""
    r = fast_sine(fmus, v_max)
    t, v = r["t"], r["v"]
    cut = ((v >= v_max) | (v <= -6.0)) & (r["inverseResidual"] != 0)
    assert np.all(r["saturated"][cut])
    eps = episodes(r["saturated"])
    for a, b in eps:  # an episode begins with a cut sample and ends tauModel after its last one
        assert cut[a]
        last = a + np.flatnonzero(cut[a:b])[-1]
        assert b - last in (100, 101) or b == len(t), (a, b, last)  # 0.1 s, to rounding
    sat_warnings = [w for w in r["warnings"] if "saturated:" in w]
    assert len(sat_warnings) == len(eps)
    assert r["statuses"] == [] and r["warning_categories"] <= {"logStatusWarning"}
    dv = np.abs(np.diff(v))[t[1:] >= 1.0]
    big = float(np.mean(dv > 0.5))
    e = r["x"] - r["xd"]
    print(f"\nvMax {v_max}: cut on {100 * np.mean(cut):.2f} % of samples, {len(eps)} episodes, "
          f"|dv| > 0.5 A on {100 * big:.3f} %, max|e| over 15-20 s {np.max(np.abs(e[t >= 15])):.3g} um, "
          f"funnelResets {r['funnelResets']}")
    assert big <= 0.005
    if v_max == 5.0:
        assert len(eps) >= 19  # at least one per period
