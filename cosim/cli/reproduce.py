"""``cosim reproduce``: the paper's Section 6 in one command.

    cosim reproduce --out runs/paper [--init rest|trajectory] [--t-end S] [--step S]
                    [--solver cosim|monolithic] [--only FIGURE ...]
"""
from __future__ import annotations

import argparse
import sys

from cosim.cli.common import EXIT_OK, add_force_option, interrupted_status, is_quiet, say
from cosim.core.names import SOLVERS
from cosim.paper import INITS


def register(subparsers) -> None:
    """Add the ``reproduce`` subcommand to the ``cosim`` parser."""
    parser = subparsers.add_parser(
        "reproduce", help="run the paper's Section 6 (Figures 4-13 and the discontinuous law) "
                          "and check its six claims")
    parser.add_argument("--out", default="runs/paper",
                        help="output folder (default runs/paper)")
    add_force_option(parser)
    parser.add_argument("--init", choices=INITS, default="rest",
                        help="arm at rest (default) or on the desired trajectory at t = 0")
    parser.add_argument("--t-end", type=float, dest="t_end", help="horizon in s (default 20)")
    parser.add_argument("--step", type=float, help="communication step in s (default 0.001)")
    parser.add_argument("--solver", choices=SOLVERS, help="cosim (default) or monolithic")
    parser.add_argument("--only", action="append", metavar="FIGURE", default=[],
                        help="run only this figure (4-13) or configuration name "
                             "(discontinuous, discontinuous_actuator); repeat or comma-separate")
    parser.set_defaults(handler=command_reproduce)


def command_reproduce(args: argparse.Namespace) -> int:
    """Run the reproduction, print progress and the claims; 0 when it ran (whatever the
    verdicts, and even if a configuration diverged: that is a result); 130/143 when SIGINT
    or SIGTERM stopped it (what ran is written)."""
    from cosim.paper.reproduce import ReproduceOptions, reproduce

    options = ReproduceOptions(out=args.out, init=args.init, t_end=args.t_end, step=args.step,
                               solver=args.solver, only=args.only, force=args.force,
                               progress=sys.stderr.isatty() and not is_quiet(args))
    reproduction = reproduce(options, say=lambda text: say(args, text))
    if reproduction.interrupted:
        print(f"cosim: interrupted by {reproduction.interrupted} after "
              f"{len(reproduction.outcomes)} configuration(s); what ran is in "
              f"{options.out}/", file=sys.stderr)
        return interrupted_status(reproduction.interrupted)
    for claim in reproduction.claims:
        verdict = {True: "holds", False: "does not hold", None: "not evaluated"}[claim["holds"]]
        say(args, f"claim {claim['id']}: {verdict}: {claim['text']}")
    say(args, f"{len(reproduction.outcomes)} configurations in {reproduction.wall_time_s:.1f} s; "
          f"report in {options.out}/report.md, claims in {options.out}/claims.json")
    return EXIT_OK
