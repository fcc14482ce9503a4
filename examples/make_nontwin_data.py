"""Make the shipped test data set ``examples/data/nontwin.csv``: measurements of an
actuator that the fitted model structure cannot reproduce exactly.

The "true" actuator is an AspiActuator FMU parameterised with 12 plays on irregular
thresholds and 2 shifts with slopes 1.3 and 1.6 -- ``aspifmu identify`` fits 8 plays on
evenly spaced thresholds and 3 shifts with slopes 1.1, 1.2, 1.8 (aspifmu.structure) --
time constant tau = 5 ms, a sensor that quantises to 10 nm and adds Gaussian noise of
5 nm std, driven with v = 2.5 e^{-0.3 t} sin(2 pi 2 t) A (a span of +-2.5 A, the paper's
is +-6 A), sampled every 0.5 ms for 8 s. The truth is written next to the data
(``nontwin_truth.json``) so that tests can close the loop around this actuator.

Run from the repository root: ``python examples/make_nontwin_data.py [OUT_DIR]``.
"""
from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
from aspifmu import AspiParameters, start_values
from aspifmu.cosim import System, simulate
from aspifmu.csvio import write_measurements
from aspifmu.fmubuild import build_fmus

TRUTH = AspiParameters(
    p0=0.09,
    p=[1.6, 0.9, 0.35, 0.3, 0.45, 0.25, 0.3, 0.2, 0.35, 0.15, 0.25, 0.3],
    r=[0.04, 0.18, 0.33, 0.47, 0.6, 0.72, 0.86, 1.0, 1.15, 1.3, 1.5, 1.75],
    q=[0.25, 0.35], c=[1.3, 1.6], g1=0.15, g2=0.4)
TAU = 5e-3                # s
SENSOR = {"sensorResolution": 0.01, "noiseStd": 0.005, "seed": 7}  # um, um
SAMPLE_TIME = 5e-4        # s
DURATION = 8.0            # s
AMPLITUDE, DECAY, FREQUENCY = 2.5, 0.3, 2.0   # A, 1/s, Hz


def excitation(t):
    """The drive current (A) at times t (s)."""
    return AMPLITUDE * np.exp(-DECAY * t) * np.sin(2 * np.pi * FREQUENCY * t)


def truth_dict():
    """The true actuator as recorded in nontwin_truth.json."""
    return {"aspi": TRUTH.to_dict(), "tau": TAU, **SENSOR}


def measure(fmu_path):
    """(time, v, x) of the true actuator under the excitation."""
    n = int(round(DURATION / SAMPLE_TIME))
    t = SAMPLE_TIME * np.arange(n + 1)
    v = excitation(t)
    system = System()
    system.add("plant", fmu_path, start_values={**start_values(TRUTH), "tau": TAU, **SENSOR})
    with system:
        system.set_input("plant.v", v)
        res = simulate(system, DURATION, SAMPLE_TIME, outputs=["plant.x"])
    return t, v, res["plant.x"]


def main(out_dir="examples/data"):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        fmus = build_fmus(tmp, ids=["AspiActuator"], update_sources=False)
        t, v, x = measure(fmus["AspiActuator"])
    write_measurements(out / "nontwin.csv", t, v, x, fmt="%.7g")
    (out / "nontwin_truth.json").write_text(json.dumps(truth_dict(), indent=2) + "\n")
    print(f"wrote {len(t)} samples to {out / 'nontwin.csv'} and the truth to "
          f"{out / 'nontwin_truth.json'}")


if __name__ == "__main__":
    main(*sys.argv[1:])
