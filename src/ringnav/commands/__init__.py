"""Subcommands of the command line outside ``ringnav.cli``: parsing, then one library call."""
