"""AspiController FMU as a package: it validates, its committed modelDescription.xml is the
generated one, its sources/ rebuild it bit-identically, and its documentation lists every
deviation from the paper. The controller's behaviour is tested in test_fmu_controller.py."""

CTRL = "AspiController"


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
    assert committed == generated, "fmu_src/AspiController/modelDescription.xml is stale: run python build.py --update-sources"
    assert "Deviations from the paper" in doc and "Worst case" in doc
    assert {"sources/ppc.c", "sources/ppc.h", "sources/model.c", "sources/inverse.c"} <= names


def test_fmpy_compile_from_sources_is_bit_identical(fmus, tmp_path, run_child):
    """sources/ holds everything to rebuild the controller (`fmpy compile`, a CMake build);
    the rebuilt binary computes bit-identical outputs. Not a skip without cmake (the test
    extra installs it into this interpreter's scripts folder, which an unactivated virtual
    env does not put on PATH): the claim would go unchecked."""
    from fmu_harness import rebuild_from_sources
    rebuilt = rebuild_from_sources(fmus[CTRL], tmp_path)
    run_child(r"""
        import numpy as np
        def go(path):
            s = H.Slave(path).init(x=1.8)
            names = ["v", "ud", "e", "z1", "zetaHat", "aHat", "DHat", "inverseResidual"]
            vr = [s.vr(n) for n in names]
            out, t, x = [], 0.0, 1.8
            for i in range(3000):
                h = 1e-4 * (1 + i % 7)
                s.fmu.setReal([s.vr("x"), s.vr("xd"), s.vr("dxd")], [x, 5 * np.sin(t), 5 * np.cos(t)])
                s.fmu.doStep(t, h)
                t += h
                o = s.fmu.getReal(vr)
                x += 0.1 * (0.8 * o[1] + 0.5 - x)  # some plant-like feedback
                out.append(o)
            return np.array(out)
        a, b = go(FMUS["original"]), go(FMUS["rebuilt"])
        assert np.array_equal(a, b), np.max(np.abs(a - b))
    """, {"original": fmus[CTRL], "rebuilt": rebuilt})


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
