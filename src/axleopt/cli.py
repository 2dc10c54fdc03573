"""The ``axleopt`` command line.

Each sub-command lives in its own module of :mod:`axleopt.commands` and provides ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``, and may map library field names to its flags in
``FLAGS``. Bad input raises
:class:`axleopt.errors.InputError`, printed here as one line (no traceback) with exit code 2; an
optimisation that did not converge exits with code 1.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from .commands.common import COMMON_FLAGS
from .errors import ConvergenceError, InputError
from .signals import Terminated

#: Sub-command modules, in the order ``axleopt --help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "params",
    "modes",
    "sweep",
    "random",
    "report",
    "tune",
    "pareto",
    "compare",
    "stability",
    "curve",
    "fatigue",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="axleopt",
        description="Dynamic axle forces of a 19-dof railway coach on track irregularities, "
        "and suspension tuning.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        mod = importlib.import_module(f"axleopt.commands.{name}")
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.__doc__)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run, _flags={**COMMON_FLAGS, **getattr(mod, "FLAGS", {})})
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        print(f"axleopt {args.command}: error: {exc.renamed(args._flags)}", file=sys.stderr)
        return 2
    except ConvergenceError as exc:
        print(f"axleopt {args.command}: not converged: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"axleopt {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated as exc:
        print(f"axleopt {args.command}: {exc}", file=sys.stderr)
        return 128 + exc.signum
    except BrokenPipeError:  # output piped into e.g. `head`, which has closed it
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
