"""Measurements of an actuator the ASPI family was not made from, written as a lab would
export them: for the identification tests of several records, validation and the
verdict (tests/test_identify_lab_data.py, tests/test_verdict.py)."""
import numpy as np

RESOLUTION = 0.03553   # um, a capacitive sensor's quantisation step
NOISE = 0.01           # um rms


def relay_actuator(v, up, down, stroke=30.0, power=1.5):
    """A Preisach-like actuator driven by positive currents only: relays switching on at
    `up` and off at `down` (< up), all off at first; x = stroke * (share on) ** power.
    It has a dead zone below min(up) and saturates above max(up)."""
    on = np.zeros(up.size, dtype=bool)
    share = np.empty(v.size)
    for k, vk in enumerate(v):
        on |= vk >= up
        on &= ~(vk <= down)
        share[k] = on.mean()
    return stroke * share ** power


def forc_records(n_records=9, n_per_leg=300, v_max=2.66, seed=7):
    """First-order reversal curves of relay_actuator: each record rises from 0 A to
    v_max, falls to its own reversal current, rises to v_max again; sensor noise and
    quantisation. Returns a list of (v, x)."""
    rng = np.random.default_rng(seed)
    up = rng.uniform(0.4, 2.4, 400)
    down = up - rng.uniform(0.05, 0.9, up.size)
    out = []
    for a in np.linspace(0.2, 2.2, n_records):
        v = np.concatenate([np.linspace(0.0, v_max, n_per_leg),
                            np.linspace(v_max, a, n_per_leg)[1:],
                            np.linspace(a, v_max, n_per_leg)[1:]])
        x = relay_actuator(v, up, down) + rng.normal(0.0, NOISE, v.size)
        out.append((v, np.round(x / RESOLUTION) * RESOLUTION))
    return out


def write_lab_csv(path, v, x, time=None):
    """A semicolon-separated file with decimal commas, headers `[Time [ms];]Current
    [A];Displacement [um]`."""
    cols = ([] if time is None else [np.asarray(time) * 1e3]) + [v, x]
    head = ([] if time is None else ["Time [ms]"]) + ["Current [A]", "Displacement [um]"]
    rows = "".join(";".join(f"{a:.9g}".replace(".", ",") for a in row) + "\n"
                   for row in zip(*cols, strict=True))
    path.write_text(";".join(head) + "\n" + rows)
    return path
