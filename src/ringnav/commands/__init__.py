"""The command line's subcommands that live outside ``ringnav.cli``: parsing, then one library call."""
