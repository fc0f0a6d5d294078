"""The command line: a thin layer over the library (``ringnav COMMAND --help``).

:mod:`ringnav.cli.main` parses and dispatches; :mod:`ringnav.cli.sweep` and
:mod:`ringnav.cli.ros2` add their subcommands, :mod:`ringnav.drivers.options`
checks the options that take a number, an address or an endpoint, and
:mod:`ringnav.cli.help` says what each ``--help`` adds to the options.
"""

from ringnav.cli.main import EXIT_MISSING_EXTRA, EXIT_USAGE, build_parser, main

__all__ = ["EXIT_MISSING_EXTRA", "EXIT_USAGE", "build_parser", "main"]
