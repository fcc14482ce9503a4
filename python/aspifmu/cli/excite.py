"""``aspifmu excite --current-range LO HI --tau-guess T --sample-time DT [--duration S]
[--out signal.csv] [--force]``: write a bench excitation that lets identification tell
the actuator's lag from its hysteresis (aspifmu.excitation, docs/excitation.md).

The CSV is comma-separated with the header ``time,v`` (s, A): apply v[k] from time[k]
on, record the displacement at every time[k], add it as a column x and run
``aspifmu identify`` on the file. An existing --out file is never replaced unless
--force.
"""

from __future__ import annotations

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``excite`` on the argparse `subparsers`."""
    e = subparsers.add_parser(
        "excite", help="write a bench signal (time,v) that makes tau identifiable",
        description="Write a current signal for the bench: one path of reversals at every "
        "depth, played at several rates around and well below 1/(2 pi tau), so that "
        "'aspifmu identify' can tell the lag from the hysteresis (docs/excitation.md).")
    e.add_argument("--current-range", type=float, nargs=2, required=True, metavar=("LO", "HI"),
                   help="the currents the signal spans, A")
    e.add_argument("--tau-guess", type=float, required=True, metavar="T",
                   help="a guess of the actuator's time constant in s (a factor 4 off is fine)")
    e.add_argument("--sample-time", type=float, required=True, metavar="DT",
                   help="the bench's sample time in s")
    e.add_argument("--duration", type=float, default=None, metavar="S",
                   help="length of the signal in s (default: 6 cycles at each frequency)")
    e.add_argument("--out", default="signal.csv", help="CSV to write (default signal.csv)")
    e.add_argument("--force", action="store_true", help="replace an existing --out file")
    e.set_defaults(func=run)
    return e


def run(args):
    """Write the signal, print what it holds; 0."""
    from ..excitation import excitation, write_excitation

    signal = excitation(args.current_range, args.tau_guess, args.sample_time, args.duration)
    write_excitation(args.out, signal, force=args.force)
    freqs = ", ".join(f"{f:.4g}" for f in signal.frequencies)
    print(f"{signal.time.size} samples of {args.sample_time:g} s ({signal.time[-1]:g} s): "
          f"{signal.cycles} cycles at each of {freqs} Hz"
          + (f" after {signal.rest:.4g} s at rest" if signal.rest > 0 else ""))
    print(f"signal written to {args.out} (apply v, record x at every time, add it as column "
          "x, then: aspifmu identify FILE)")
    return 0
