"""The command line: `scorbot-drake COMMAND --scenario NAME_OR_FILE ...`.

Commands:
  simulate  the closed loop on the task, headless: DIR/log.npz, DIR/metrics.json,
            DIR/scenario.yaml, the figures and DIR/report.html (--no-report: without them), a summary.
  compare   the neural, adaptive and PD controllers on the same task (neural for several
            seeds), in parallel processes: DIR/compare.json, compare.md, compare.png, runs/,
            report.html.
  station   the simulated arm behind LCM, in lockstep or real time: waits for `control`
            (docs/hardware-interface.md); DIR/log.npz, metrics.json, report.html.
  control   the controller behind LCM: drives a `station` or a real arm's driver, checking the
            arm it meets.
  check-driver  a communication test of a driver of one's own: holds the arm still, prints a
            table of what passes and what to fix.
  import-lcm  an lcm-logger recording of the wire as a run folder.
  excite    an excitation run for identification: DIR/log.npz, metrics.json, excitation.json.
  identify  the arm's dynamics from excitation runs: the base parameters, a consistent estimate,
            identified.urdf (docs/identification.md).
  report    DIR/report.html for a simulate or compare folder: one offline page with the
            figures of merit beside the paper's, the figures, the scenario and a 3D replay.
  replay    a saved run played in Meshcat (a browser page), looped, until Enter or Ctrl-C.
  sweep     an uncertainty study: N scenarios drawn with --vary KEY=LOW:HIGH, neural and
            adaptive on each, on the local cores or a Dask cluster (--address): DIR/rows.csv,
            summary.json, summary.png; an interrupted sweep resumes.
  plot      Figs. 4 to 6 of the paper from a run's folder, and the tip's path on the surface (7).
  reference the desired task sampled at the plant step (.npz), Fig. 3, and its first pose (--start).
  press   the arm held by a constant (statics) torque presses on the table; prints the
          measured force beside the commanded one.
  slide   the tip on the contact rig, pressed at 10 N and slid; prints T/N beside mu.
  controllers  the controllers by name (control/registry.py), each with what its f_hat is.
  keys    every scenario key with its type, default and meaning (docs/scenario.md).
"""

from __future__ import annotations

import argparse
import gc
import sys
import warnings

from ..common.checks import ScenarioError
from ..runs.checkpoint import WriteError
from ..wire.messages import LinkFailure
from .ident import add_ident_commands
from .runs import add_run_commands
from .split import add_split_commands
from .studies import add_study_commands
from .tools import add_tool_commands


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="scorbot-drake", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"scorbot-drake {_version()}")
    sub = p.add_subparsers(dest="command", required=True)
    add_run_commands(sub)
    add_split_commands(sub)
    add_ident_commands(sub)
    add_study_commands(sub)
    add_tool_commands(sub)
    return p


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("scorbot-drake")
    except PackageNotFoundError:  # run from a checkout that is not installed
        from .. import __version__

        return __version__


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"scorbot-drake: warning: {' '.join(str(message).split())}", file=file or sys.stderr)


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    warnings.showwarning = _one_line_warning  # a scenario's old form, say: one line, not a traceback's three
    try:
        return args.func(args)
    except ScenarioError as e:
        print(f"scorbot-drake: error: {e}", file=sys.stderr)
        return 2
    except LinkFailure as e:  # the other side of the wire: gone, silent, or a second controller
        print(f"scorbot-drake: {args.command} stopped: {e}", file=sys.stderr)
        return 1
    except OSError as e:  # a file that could not be written or read: one line naming it
        name = f" {e.filename}" if getattr(e, "filename", None) else ""
        print(f"scorbot-drake: error:{name} {e.strerror or e}" if not isinstance(e, WriteError)
              else f"scorbot-drake: error: {e}", file=sys.stderr)
        return 1
    finally:
        if argv is None:  # the command line's own process, about to exit: its last garbage
            gc.freeze()  # collections would walk every object Drake, numba and the run made (0.3 s)
