"""Sweeping sim.* keys: one batch per combination of their values, every row replayable,
and a combination the engine refuses marks only its own rows invalid."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("pyarrow")
import pyarrow.parquet as pq
from replay import assert_rows_replay

from ringnav.cli import main

SIM_GRID = """
[sweep]
base = "fig3"
set = ["sim.t_final=0.6"]
seed = 2
chunk_size = 4

[grid]
"sim.dt" = {values = [0.001, 0.002, 0.007]}
"controller.sign" = {values = ["explicit", "implicit"]}
"sim.max_step" = {values = [0.001, 0.0005]}
"""


def test_sim_keys_sweep_and_replay(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "sim.toml"
    spec.write_text(SIM_GRID)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    rows = pq.read_table(out / "results.parquet").to_pydict()
    assert len(rows["run"]) == 12
    bad = [i for i, dt in enumerate(rows["sim.dt"]) if dt == 0.007]
    assert {rows["status"][i] for i in bad} == {"invalid"}  # 0.6 s is not whole periods
    assert all("sim.t_final" in rows["error"][i] for i in bad)
    good = [i for i in range(12) if i not in bad]
    assert {rows["status"][i] for i in good} == {"ok"}
    # Different periods give different runs; each row replays with `ringnav run`.
    assert len({round(rows["peak_abs_v"][i], 12) for i in good}) > 2
    assert_rows_replay(spec, out, rows, good, capsys)
