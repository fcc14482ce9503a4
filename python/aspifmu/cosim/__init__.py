"""Fixed-step co-simulation of connected FMI 2.0 co-simulation FMUs (a master algorithm).

fmpy simulates one FMU at a time. This module connects any number of FMI 2.0 co-simulation
FMUs by variable names and steps them together::

    from aspifmu.cosim import System, simulate, write_csv

    system = System()
    system.add("controller", "AspiController.fmu", start_values={"mode": 1})
    system.add("plant", "AspiActuator.fmu", start_values={"x0": 1.8})
    system.connect("plant.x", "controller.x")
    system.connect("controller.v", "plant.v")
    system.set_input("controller.xd", lambda t: 5 * math.sin(t))
    result = simulate(system, stop_time=45, step_size=1e-3)
    write_csv(result, "closed_loop.csv")

The result is a numpy structured array like the one ``fmpy.simulate_fmu`` returns: a ``time``
column and one column ``"<instance>.<variable>"`` per recorded variable (float64 for Real,
int32 for Integer, bool for Boolean).

Timing semantics (fixed step h, communication points t_k = t0 + k*h, k = 0..n)
------------------------------------------------------------------------------
* Initialisation. The instances are initialised one after the other in the stepping order
  (below): instantiate, set the start values, setupExperiment(t0, stop), enter initialisation
  mode, set the inputs at t0 (external inputs evaluated at t0; connected inputs from instances
  already initialised), exit initialisation mode, read its outputs. A connected input whose
  source comes later in the order (a connection that closes a loop) keeps its start value
  during initialisation; give it the source's initial value with ``start_values`` if that
  matters (e.g. the controller's ``x`` = the plant's ``x0``).
* Row 0 of the result holds the values read after initialisation, at t0.
* Macro step k, [t_k, t_k+1), Gauss-Seidel (default): the instances are visited in order; each
  gets its inputs -- external inputs at t_k, connected inputs from the latest value of their
  source (the source's output at t_k+1 if the source came earlier in the order and has already
  stepped, at t_k otherwise) -- then ``fmi2DoStep(t_k, h)``, then its outputs are read.
* Macro step k, Jacobi: every instance gets its inputs from the values at t_k (external inputs
  at t_k, connected inputs from the outputs read at the end of step k-1, or after
  initialisation), then every instance steps, then all outputs are read.
* Row k+1 holds what the FMUs report after step k, i.e. the values at t_k+1. For a recorded
  *input* that is the value held over [t_k, t_k+1) (the value the FMU reports at t_k+1).
* External inputs, computed on the time grid before the run: a callable f is given the
  whole grid first and its result used if it is an array of the grid's shape (e.g.
  ``lambda t: 5 * np.sin(t)``), else it is called at each t_k; a 1-D array of length n+1
  is sampled, value k at t_k; an (m, 2) array of (t, value) rows is linearly interpolated at t_k (held
  constant outside its time range); a scalar is constant. Over a macro step the value at its
  start is held (the FMUs see zero-order hold inputs), also in the sub-steps of a rollback.

The Gauss-Seidel order is described in ``aspifmu.cosim.ordering``, step rejection with
rollback in ``aspifmu.cosim.stepping``.

Errors
------
Unknown instances or variables, connections that are not output -> input or not of the same
type, an input that is fed twice: ``ValueError`` naming the variable. An FMU call that fails:
``FMUError`` (a ``RuntimeError``) naming the instance, the call, the time and the FMU's log.
Every instance is terminated (where allowed) and freed on every path (try/finally);
``open_instances()`` counts the instances currently alive in this process.

Engines: the stepping loop runs compiled by default (``aspifmu.cosim._loop``: every macro
step in C, the fmi2 functions called by address; ``realtime=True`` paces it to wall-clock
time, see docs/realtime.md); ``engine="python"`` runs the reference loop in Python. Both
give bit-identical results.

Modules: ``system`` (the description), ``fmu`` (the only code touching fmpy and the FMU
binaries), ``ordering`` (graph code), ``inputs`` (external inputs on the time grid),
``master`` (plan, initialise, run, result), ``stepping`` (the Python loop), ``compiled``
(the compiled loop's Python side), ``csvio``.
"""

from .csvio import read_csv, write_csv
from .fmu import FMUError, open_instances
from .master import simulate
from .system import System

__all__ = [
    "System",
    "simulate",
    "write_csv",
    "read_csv",
    "FMUError",
    "open_instances",
]
