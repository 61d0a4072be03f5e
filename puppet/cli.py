"""The ``puppet`` command line: one sub-command per way of using the system.

Each sub-command lives in the module that owns it and exposes
``add_arguments(parser)`` and ``run(args) -> int``; this file only lists them,
so ``puppet --help`` stays fast (modules load on use).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "twin": ("puppet.onboard.twin_demo", "show the digital twin in the viewer or render it to a video"),
    "onboard": ("puppet.onboard.main", "run the onboard process (policies, safety, telemetry) on the twin"),
    "operator": ("puppet.operator.app", "the operator's desktop app: puppeteer the robot live"),
    "check": ("puppet.show.check", "validate show files, animation clips and button maps"),
    "play": ("puppet.show.player", "play a show on the twin, headless and faster than real time"),
    "remote": ("puppet.show.remote", "send operator inputs and cues to a running robot over Zenoh"),
    "soak": ("puppet.reliability.soak", "hours of random puppeteering on the twin with disturbances: falls, tracking, memory"),
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The full parser, or (``only``) one with just that sub-command, to start fast."""
    parser = argparse.ArgumentParser(prog="puppet", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        if only is not None and name != only:
            continue
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        importlib.import_module(module).add_arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv[0] if argv and argv[0] in COMMANDS else None)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    return int(importlib.import_module(args._module).run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
