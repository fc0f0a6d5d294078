"""Parameter sweeps: TOML specs, chunked runs (in-process or on Dask), tidy results."""

from ringnav.sweep.spec import SweepSpec, load_spec, parse_spec, replay_command

__all__ = ["SweepSpec", "load_spec", "parse_spec", "replay_command"]
