"""<InitialUnknowns> carry dependencies that match what the FMUs compute at initialisation
(without them FMI 2.0 reads "depends on every input", and OMSimulator sees an algebraic
loop in the closed loop at initialisation)."""
from fmpy import read_model_description
from host import Host


def _initial_inputs(md):
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    return {u.variable.name: {d.name for d in u.dependencies if d.name in inputs} for u in md.initialUnknowns}


def test_declared_dependencies(fmus):
    plant = read_model_description(str(fmus["AspiActuator"]))
    assert _initial_inputs(plant) == {"x": set(), "u": {"v"}}
    controller = _initial_inputs(read_model_description(str(fmus["AspiController"])))
    assert controller["v"] == {"x", "xd", "dxd"}
    assert controller["e"] == {"x", "xd"}
    assert controller["rho"] == controller["funnelLow"] == controller["funnelUp"] == set()
    reference = _initial_inputs(read_model_description(str(fmus["AspiReference"])))
    assert reference == {"xd": set(), "dxd": set()}
    for fmu in fmus.values():
        md = read_model_description(str(fmu))
        parameters = {v.name for v in md.modelVariables if v.causality == "parameter"}
        for u in md.initialUnknowns:
            assert parameters <= {d.name for d in u.dependencies}, u.variable.name
            indices = [md.modelVariables.index(d) for d in u.dependencies]
            assert indices == sorted(indices)


def _initial_outputs(fmu_path, v):
    h = Host(fmu_path).enter()
    vr = [h.vr("x"), h.vr("u")]
    try:
        h.set(x0=1.8, v=v)
        in_mode = h.fmu.getReal(vr)
        h.fmu.exitInitializationMode()
        assert h.fmu.getReal(vr) == in_mode
        return in_mode
    finally:
        h.fmu.terminate()
        h.free()


def test_plant_outputs_at_initialisation_follow_the_declaration(fmus):
    """In initialisation mode the plant's x is the measurement of x0 whatever v is, and u
    moves with v: the declared dependencies are the FMU's behaviour."""
    outputs = [_initial_outputs(fmus["AspiActuator"], v) for v in (0.0, 2.5, -4.0)]
    assert [x for x, _u in outputs] == [1.8, 1.8, 1.8]
    assert len({u for _x, u in outputs}) == 3
