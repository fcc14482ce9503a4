"""AspiController FMU as a package: its interface (names, units, defaults), it validates, its
committed modelDescription.xml is the generated one, its sources/ rebuild it bit-identically,
and its documentation lists every deviation from the paper. The controller's behaviour is
tested in test_fmu_controller.py."""
import pytest
from controller_loop import ACT, CTRL, CTRL_OUTPUTS
from fmpy import read_model_description
from host import run_in_child
from rebuild import rebuild_from_sources


def test_interface_names_units_and_defaults(fmus):
    v = {x.name: x for x in read_model_description(str(fmus[CTRL])).modelVariables}
    for name in ("x", "xd", "dxd"):
        assert v[name].causality == "input" and v[name].type == "Real"
    for name in CTRL_OUTPUTS + ["inFunnel"]:
        assert v[name].causality == "output"
    assert v["inFunnel"].type == "Boolean" and v["mode"].type == "Integer"
    assert v["v"].unit == "A" and v["x"].unit == "um" and v["dxd"].unit == "um/s"
    defaults = {"vMin": -6, "vMax": 6, "k1": 45, "etaZeta": 1, "GammaA": 1, "etaD": 40,
                "rho0": 1, "rhoInf": 0.07, "lambda": 1, "Mlow": -10, "Mup": 10, "zeta0": 0.1,
                "a0": 0, "D0": 0, "mode": 1, "p0": 0.0284, "p[1]": 0.8593, "r[8]": 3.6177,
                "q[3]": 0.2777, "c[3]": 1.8, "g1": 0.0497, "g2": 0.6205, "R1": 100,
                "nPlay": 8, "nShift": 3}
    for name, value in defaults.items():
        assert v[name].causality == "parameter", name
        assert float(v[name].start) == pytest.approx(value, abs=0), name
    for name in ("zetaMin", "zetaMax", "DMax", "satWidth"):
        assert v[name].causality == "parameter"
    # the estimated model's names and value references are the actuator's
    act = {x.name: x for x in read_model_description(str(fmus[ACT])).modelVariables}
    for name in ["p0", "nPlay", "nShift", "g1", "g2", "R1"] + [f"{a}[{i}]" for a in "pr" for i in range(1, 17)] \
            + [f"{a}[{i}]" for a in "qc" for i in range(1, 9)]:
        assert (v[name].valueReference, v[name].start, v[name].unit) == \
               (act[name].valueReference, act[name].start, act[name].unit), name


def test_validation_reports_no_problem(fmus):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(fmus[CTRL])) == []


def test_committed_model_description_is_the_generated_one(fmus):
    import zipfile
    from pathlib import Path
    committed = (Path(__file__).resolve().parent.parent / "fmu_src" / CTRL / "modelDescription.xml").read_text("utf-8")
    with zipfile.ZipFile(fmus[CTRL]) as zf:
        generated = zf.read("modelDescription.xml").decode("utf-8")
        doc = zf.read("documentation/index.html").decode("utf-8")
        names = set(zf.namelist())
    assert committed == generated, (
        "fmu_src/AspiController/modelDescription.xml is stale: run python build.py --update-sources")
    assert "Deviations from the paper" in doc and "Worst case" in doc
    assert {"sources/ppc.c", "sources/ppc.h", "sources/model.c", "sources/inverse.c"} <= names


@pytest.mark.slow
def test_fmpy_compile_from_sources_is_bit_identical(fmus, tmp_path):
    """sources/ holds everything to rebuild the controller (`fmpy compile`, a CMake build);
    the rebuilt binary computes bit-identical outputs. Not a skip without cmake (the test
    extra installs it into this interpreter's scripts folder, which an unactivated virtual
    env does not put on PATH): the claim would go unchecked."""
    rebuilt = rebuild_from_sources(fmus[CTRL], tmp_path)
    out = run_in_child("rebuild.same_outputs", str(fmus[CTRL]), str(rebuilt))
    assert out["equal"], out["max_difference"]


def test_documentation_lists_every_addition_to_the_paper_as_a_deviation(fmus):
    """Each controller parameter the paper does not have is explained in the FMU's
    documentation under "Deviations from the paper", as are the sampled-data discretisation,
    the exact inverse and the worst-case step bound."""
    import re
    import zipfile
    with zipfile.ZipFile(fmus[CTRL]) as zf:
        doc = zf.read("documentation/index.html").decode("utf-8")
    deviations = doc.split("Deviations from the paper", 1)[1].split("</ul>", 1)[0]
    for name in ("satWidth", "zetaMin", "zetaMax", "DMax", "vMin", "vMax", "zeta0", "a0", "D0",
                 "ASPI_PPC_EDGE"):
        assert f"<code>{name}</code>" in deviations or name in re.sub("<[^>]+>", "", deviations), name
    for topic in ("Sampled data", "Signs", "The factor r1", "Projection", "The inverse"):
        assert f"<b>{topic}</b>" in deviations, topic
    assert "<code>ASPI_INVERSE_MAX_ITER</code> = 64" in doc and "Worst case" in doc
