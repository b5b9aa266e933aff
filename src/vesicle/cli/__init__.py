"""The ``vesicle`` command line (:mod:`vesicle.cli.command`): a module per group of
subcommands (relax, impurities, show, filaments) and the flag checks (checks)."""

from vesicle.cli.command import build_parser, main

__all__ = ["build_parser", "main"]
