"""AspiController's step limits over the actuator time constants [tauMin, tauModel]
(issue 18, docs/timescale.md sections 4-5): the outputs stepLimit and stepLimitDelayed are
found again by bisection on an independent model of the linearised sampled loop (state
matrices and their eigenvalues here, a Schur-Cohn test on the characteristic polynomial in
the C code), the zetaHat cap covers tauMin, and a few closed loops confirm what the
limits say."""
import math

import numpy as np
import pytest
from controller_loop import run_loop, sign_change_fraction, sine
from fmpy.fmi1 import FMICallException
from host import Host

CTRL = "AspiController"
TAU_REF = 0.1
ZETA_LOOP, ZETA_SAMPLE = 2.0, 0.2      # ASPI_PPC_ZETA_LOOP, ASPI_PPC_ZETA_SAMPLE of ppc.h
GRID_TAU, GRID_ZETA = 3, 9             # ASPI_PPC_GRID_TAU, ASPI_PPC_GRID_ZETA


def effective(fmus, **start):
    """The controller's effective parameters and limits after initialisation."""
    s = Host(fmus[CTRL]).init(x=0.0, **start)
    try:
        names = ["k1", "etaZeta", "DMax", "zeta0", "zetaMin", "zetaMax", "tauMin", "filterTau"]
        p = {n: s.get(n + "Eff") for n in names}
        p.update(tauModel=s.get("tauModel"), rho0=s.get("rho0"), rhoInf=s.get("rhoInf"),
                 lam=s.get("lambda"), Mlow=s.get("Mlow"), Mup=s.get("Mup"),
                 satWidth=s.get("satWidth"), stepLimit=s.get("stepLimit"),
                 stepLimitDelayed=s.get("stepLimitDelayed"))
        return p
    finally:
        s.free()


def loop_gain(p):
    c = 0.5 * (1 / -p["Mlow"] + 1 / p["Mup"])
    robust = p["DMax"] * c / p["satWidth"]
    return p["k1"] + max(robust / p["rhoInf"], (p["lam"] * (p["rho0"] - p["rhoInf"]) + robust) / p["rho0"])


def zeta_upper(p, h):
    cap = 1 / (math.expm1(h / p["tauMin"]) * loop_gain(p))
    return max(p["zetaMin"], min(p["zetaMax"], cap))


def loop_matrix(phi, phim, L, G, B, delayed, adapt):
    """The linearised loop as a state-space map on (e_k, y_{k-1}, u_{k-1}, w_k):
    the actuator e_{k+1} = phi e_k + (1 - phi) u_applied (u_applied = u_k, or u_{k-1} with
    a delay); the filter predicts p_k = phim y_{k-1} + (1 - phim) u_{k-1} and estimates
    y_k = p_k + L (e_k - p_k); the command u_k = -G y_k + w_k; the estimate
    w_{k+1} = w_k - B y_k (w = u_d1 zeta~, only with the zetaHat loop)."""
    p = np.array([0.0, phim, 1 - phim, 0.0])
    y = L * np.array([1.0, 0.0, 0.0, 0.0]) + (1 - L) * p
    u = -G * y + (np.array([0.0, 0.0, 0.0, 1.0]) if adapt else 0.0)
    applied = np.array([0.0, 0.0, 1.0, 0.0]) if delayed else u
    A = np.array([phi * np.array([1.0, 0.0, 0.0, 0.0]) + (1 - phi) * applied, y, u,
                  np.array([0.0, 0.0, 0.0, 1.0]) - B * y])
    keep = [0, 1, 2] + ([3] if adapt else [])
    return A[np.ix_(keep, keep)]


def stable(p, h, delayed):
    """Every point of the grid of ppc_loop_stable has spectral radius < 1."""
    K, hi = loop_gain(p), zeta_upper(p, h)
    w = min(ZETA_LOOP * p["k1"], ZETA_SAMPLE / h)
    L = -math.expm1(-h / p["filterTau"]) if p["filterTau"] > 0 else 1.0
    phim = math.exp(-h / p["tauModel"])
    adapt = p["etaZeta"] > 0 and p["k1"] > 0
    for tau in np.linspace(p["tauMin"], p["tauModel"], GRID_TAU):
        phi = math.exp(-h / tau)
        for zeta in np.linspace(p["zetaMin"], hi, GRID_ZETA):
            A = loop_matrix(phi, phim, L, zeta * K, h * zeta * w * w, delayed, adapt)
            if np.max(np.abs(np.linalg.eigvals(A))) >= 1.0:
                return False
    return True


def admits_zeta0(p, h):
    return zeta_upper(p, h) >= p["zeta0"]


CASES = {
    "defaults": {},
    "tauMin 0.04": {"tauMin": 0.04},
    "tauMin 0.07": {"tauMin": 0.07},
    "no filter": {"filterTau": 0.0},
    "no filter, tauMin 0.04": {"filterTau": 0.0, "tauMin": 0.04},
    "filter 30 ms, tauMin 0.04": {"filterTau": 0.03, "tauMin": 0.04},
    "tauModel 1 ms, tauMin 0.5 ms": {"tauModel": 1e-3, "tauMin": 5e-4},
    "k1 90, etaZeta 0, no filter": {"k1": 90.0, "etaZeta": 0.0, "filterTau": 0.0},
}


@pytest.mark.parametrize("delayed", [0, 1], ids=["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("start", CASES.values(), ids=CASES.keys())
def test_step_limit_is_the_boundary_found_by_bisection(fmus, start, delayed):
    """Just below the FMU's limit the independent model is stable at every step up to it
    and zetaHat's bound admits zeta0; just above, one of the two fails; and a bisection of
    that predicate from 0 (in the C code's scan) ends at the FMU's value."""
    p = effective(fmus, **start)
    limit = p["stepLimitDelayed" if delayed else "stepLimit"]
    ok = lambda h: admits_zeta0(p, h) and stable(p, h, delayed)  # noqa: E731
    for h in limit * np.geomspace(1 / 1024, 0.999, 60):
        assert ok(h), f"h = {h:g} below the limit {limit:g} is not covered"
    assert not ok(limit * 1.001)
    # the bound alone: tauMin ln(1 + 1/(zeta0 K)), the stability only where it binds
    bound = p["tauMin"] * math.log1p(1 / (p["zeta0"] * loop_gain(p)))
    assert limit <= bound * (1 + 1e-12)
    if limit < bound * (1 - 1e-9):
        assert not stable(p, limit * 1.001, delayed)


def test_the_cap_covers_the_fastest_actuator(fmus):
    """zetaCap uses tauMin: at zetaCap the delay-free pole phi - (1 - phi) zetaCap K is 0
    for tau = tauMin and positive for every slower actuator."""
    h = 4e-3
    s = Host(fmus[CTRL]).init(x=0.0, tauMin=0.04, zetaMax=1.0)
    try:
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
        cap, K = s.get("zetaCap"), loop_gain(effective(fmus, tauMin=0.04))
    finally:
        s.free()
    for tau, sign in ((0.04, 0), (0.07, 1), (0.1, 1)):
        phi = math.exp(-h / tau)
        pole = phi - (1 - phi) * cap * K
        assert (abs(pole) < 1e-12) if sign == 0 else pole > 0


def test_defaults_keep_the_bound_limit(fmus):
    """At the defaults (tauMin = tauModel) the stability of both timings holds up to the
    bound's step, so both limits are tauModel ln(1 + 1/(zeta0 K)) = 0.127 tauModel."""
    p = effective(fmus)
    assert p["tauMin"] == p["tauModel"] == 0.1
    bound = 0.1 * math.log1p(1 / (p["zeta0"] * loop_gain(p)))
    assert p["stepLimit"] == pytest.approx(bound, rel=1e-12)
    assert p["stepLimitDelayed"] == pytest.approx(bound, rel=1e-12)


@pytest.mark.parametrize("tau_min", [-1e-3, 0.2])
def test_tau_min_outside_its_range_is_refused(fmus, tau_min):
    s = Host(fmus[CTRL])
    with pytest.raises(FMICallException):
        s.init(x=0.0, tauMin=tau_min)
    assert "Mode: tauMin = " in s.last_error()
    s.free()


def _run(fmus, h, T, ctrl, tau, jacobi):
    return run_loop(fmus, h, T, *sine(5.0, 1.0), ctrl=ctrl, act={"tau": tau, "x0": 1.8}, jacobi=jacobi)


@pytest.mark.slow
def test_jacobi_at_the_papers_tau_holds_the_funnel(fmus):
    """Jacobi, tau = 0.1 s, h = 7 ms (inside both limits), 42 s: the zetaHat loop, kept
    slow against the sample rate, no longer breaks the delayed loop (it made 6 funnel
    re-initialisations with the bound 2 k1 alone)."""
    r = _run(fmus, 7e-3, 42.0, {}, 0.1, True)
    assert r["funnelResets"] == 0 and not [w for w in r["warnings"] if "step limit" in w]
    assert sign_change_fraction(r["v"], r["t"]) <= 0.05
    t, e = r["t"], r["x"] - r["xd"]
    assert np.max(np.abs(e[t >= 37.0])) <= 0.1


@pytest.mark.slow
def test_tau_min_keeps_the_loop_quiet_and_warns_where_a_limit_is_passed(fmus):
    """Actuator tau = 0.04 s, tauModel = 0.1 s, tauMin = 0.04 s, h = 4 ms, Gauss-Seidel: the
    cap for tauMin keeps the loop from alternating (with tauMin = tauModel and no filter: a
    period-2 cycle). With the default filter h is inside both limits (5.1 ms) and nothing
    is logged; without the filter the delayed loop's limit is 1.8 ms, and the first step
    warns once, naming both limits."""
    quiet = _run(fmus, 4e-3, 20.0, {"tauMin": 0.04}, 0.04, False)
    assert not [w for w in quiet["warnings"] if "step limit" in w]
    assert quiet["funnelResets"] == 0 and sign_change_fraction(quiet["v"], quiet["t"]) <= 0.05
    r = _run(fmus, 4e-3, 20.0, {"tauMin": 0.04, "filterTau": 0.0}, 0.04, False)
    limit = [w for w in r["warnings"] if "step limit" in w]
    assert len(limit) == 1 and "tauMin = 0.04" in limit[0] and "Jacobi" in limit[0]
    assert r["statuses"] == [] and r["warning_categories"] == {"logStatusWarning"}  # fmi2OK
    assert r["funnelResets"] == 0 and sign_change_fraction(r["v"], r["t"]) <= 0.05
    cycle = _run(fmus, 4e-3, 20.0, {"filterTau": 0.0}, 0.04, False)
    assert sign_change_fraction(cycle["v"], cycle["t"]) > 0.5


@pytest.mark.slow
def test_tau_min_holds_a_delayed_loop_the_default_loses(fmus):
    """Jacobi, actuator tau = 0.04 s, tauModel = 0.1 s, h = 2.5 ms: with tauMin = tauModel
    the loop oscillates and leaves the funnel; with tauMin = 0.04 s it holds it (and warns
    that h is beyond its conservative delayed limit)."""
    without = _run(fmus, 2.5e-3, 20.0, {"filterTau": 0.0}, 0.04, True)
    assert without["funnelResets"] > 0
    held = _run(fmus, 2.5e-3, 20.0, {"tauMin": 0.04, "filterTau": 0.0}, 0.04, True)
    assert held["funnelResets"] == 0 and sign_change_fraction(held["v"], held["t"]) <= 0.05


def _stable_at_every_step(p, delayed, kappa, ratios):
    global ZETA_SAMPLE
    saved, ZETA_SAMPLE = ZETA_SAMPLE, kappa
    try:
        return all(stable(p, r * p["tauModel"], delayed) for r in ratios)
    finally:
        ZETA_SAMPLE = saved


def test_the_zeta_loop_sample_bound_is_the_largest_of_the_documented_choices(fmus):
    """docs/timescale.md section 4: of kappa in 0.1, 0.2, 0.3, 0.5, 0.2 is the largest for
    which the delayed loop (defaults, no filter) is stable at every h/tau up to 1; without
    the bound (kappa = infinity, omega = 2 k1 alone) it is not."""
    p = dict(effective(fmus), filterTau=0.0)
    ratios = np.geomspace(1e-3, 1.0, 120)
    verdict = {k: _stable_at_every_step(p, 1, k, ratios) for k in (0.1, 0.2, 0.3, 0.5, math.inf)}
    assert verdict == {0.1: True, 0.2: True, 0.3: False, 0.5: False, math.inf: False}
    assert ZETA_SAMPLE == 0.2


@pytest.mark.parametrize("start,limit,delayed_limit", [
    ({}, 12.7e-3, 12.7e-3),
    ({"tauMin": 0.04, "filterTau": 0.0}, 5.10e-3, 1.8e-3),
    ({"tauMin": 0.04}, 5.10e-3, 5.10e-3),
])
def test_the_documented_limits(fmus, start, limit, delayed_limit):
    """The values docs/timescale.md section 5 quotes, to the digits it quotes them."""
    p = effective(fmus, **start)
    digits = lambda v: float(f"{v:.2g}") if v < 2.5e-3 else float(f"{v:.3g}")  # noqa: E731
    assert digits(p["stepLimit"]) == limit and digits(p["stepLimitDelayed"]) == delayed_limit
