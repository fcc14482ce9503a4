"""docs/guarantees.md: the numbers it marks with a dagger, recomputed from the FMU and the
core, and mode 2's stability bounds verified by bisection on the linear loop and by
closed-loop runs on either side of the bound."""
import math
from pathlib import Path

import numpy as np
import pytest
from aspifmu import paper_parameters
from controller_loop import CTRL, run_loop
from host import Host

DOC = (Path(__file__).resolve().parents[1] / "docs" / "guarantees.md").read_text(encoding="utf-8")
TAU, H = 0.1, 1e-3


def outputs_after_one_step(fmus, h, names, **start):
    ctrl = Host(fmus[CTRL], name=CTRL)
    try:
        ctrl.init(**start)
        ctrl.fmu.doStep(0.0, h)
        return [ctrl.get(n) for n in names]
    finally:
        ctrl.free()


def test_projection_bound_can_exclude_the_true_value(fmus):
    """At h/tau = 0.12 the sampled-loop cap of zetaHat is barely above tau = 1/b_p of the
    exact model, so a model whose slope is a few per cent too large puts 1/b_p outside."""
    cap, = outputs_after_one_step(fmus, 0.12 * TAU, ["zetaCap"])
    ratio = cap / TAU
    assert 1.0 < ratio < 1.2
    assert f"ζ_cap = {ratio:.2f}·τ" in DOC
    assert f"φ'(Λ) < {1 / ratio:.3f}" in DOC
    assert f"by more than {100 * (ratio - 1):.1f} %" in DOC  # estimated slope / true = 1/phi'


def test_dmax_is_far_below_lemma_3(fmus):
    """Lemma 3 with the exact model (phi' = 1): D = 2 R1, D-bar = b D = 2 R1 / tau."""
    dmax, = outputs_after_one_step(fmus, H, ["DMaxEff"])
    r1 = paper_parameters().R1
    bound = 2 * r1 / TAU
    assert f"`D̄ = 2·R1/τ` = {bound:,.0f} µm/s" in DOC
    assert round(bound / dmax) == 100 and "a hundred times DMax" in DOC


def spectral_radius(kp, ki, h, tau_model, tau_actuator, gain=1.0):
    """Of the mode 2 loop e+ = phi_a e - k q_a (kp e + I), I+ = I + ki h e."""
    phi = math.exp(-h / tau_actuator)
    q = gain * (1 - phi)
    return max(abs(np.linalg.eigvals([[phi - q * kp, -q], [ki * h, 1.0]])))


def bisect(stable, lo, hi, n=60):
    """The boundary between stable(lo) != stable(hi), geometric bisection."""
    assert stable(lo) != stable(hi)
    for _ in range(n):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if stable(mid) == stable(lo) else (lo, mid)
    return hi


@pytest.fixture(scope="module")
def gains(fmus):
    return outputs_after_one_step(fmus, H, ["piKp", "piKi"], mode=2)


def test_mode2_tau_bound(gains):
    kp, ki = gains
    ratio = bisect(lambda r: spectral_radius(kp, ki, H, TAU, r * TAU) < 1, 1e-3, 1.0)
    assert f"`τ_a > {ratio:.4f}·tauModel`" in DOC
    # every slower actuator stays stable
    assert all(spectral_radius(kp, ki, H, TAU, r * TAU) < 1 for r in (1.01 * ratio, 0.5, 1, 3, 100))


def test_mode2_gain_bound(gains):
    kp, ki = gains
    k = bisect(lambda g: spectral_radius(kp, ki, H, TAU, TAU, g) < 1, 1.0, 1e3)
    assert f"`k` up to {k:.1f}" in DOC


@pytest.mark.parametrize("side", [1.05, 0.95])
def test_mode2_tau_bound_in_closed_loop(fmus, gains, side):
    """The FMUs on either side of the bound (actuator tau = side x bound, tauModel = 0.1 s,
    xd = 0 from a small error): the error decays above the bound and grows below it."""
    kp, ki = gains
    ratio = bisect(lambda r: spectral_radius(kp, ki, H, TAU, r * TAU) < 1, 1e-3, 1.0)
    zero = lambda t: 0 * t  # noqa: E731
    r = run_loop(fmus, H, 3.0, zero, zero, ctrl={"mode": 2, "x": 0.01},
                 act={"tau": side * ratio * TAU, "x0": 0.01})
    e = np.abs(r["e"])
    if side > 1:
        assert e[-500:].max() < 0.1 * e[0]
    else:
        assert e[-500:].max() > 10 * e[0]
