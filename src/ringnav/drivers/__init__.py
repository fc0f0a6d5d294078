"""The library calls behind the commands: run a scenario, write its outputs."""
