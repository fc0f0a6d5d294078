"""Every row a sweep accepted replays with `ringnav run` to 1e-9: references, signs,
disturbances, the speed governor, the drift observer, lane changes and the ring exit mixed in
sweeps, each row through its --replay command."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("pyarrow")
import pyarrow.parquet as pq
from replay import assert_rows_replay

from ringnav.cli import main

MIXED = """
[sweep]
base = "fig3"
set = ["sim.t_final=0.6", "controller.phi=0.05"]
seed = 5
chunk_size = 5

[grid]
"reference.kind" = {values = ["vdp", "circle"]}
"reference.phase" = {values = [0.5, 2.0]}
"controller.sign" = {values = ["explicit", "implicit", "saturation"]}
"disturbance.kind" = {values = ["sinusoid", "random"]}
"""


GOVERNED_OBSERVED = """
[sweep]
base = "fig3"
set = ["sim.t_final=0.6", "controller.sign=implicit", "sim.dt=0.01", "sim.max_step=0.005"]
seed = 9
chunk_size = 4

[grid]
"reference.v_max" = {values = [0.0, 0.9]}
"reference.omega_max" = {values = [0.0, 1.1]}
"controller.observer_gain" = {values = [0.0, 0.5, 1.0]}
"""


LANES = """
[sweep]
base = "lane-change"
set = ["sim.t_final=1.2", "maneuver.lanes=[[0.2, 2.4], [0.7, 1.9]]", "sim.dt=0.01"]
seed = 3
chunk_size = 3

[grid]
"maneuver.lane_change_time" = {values = [0.3, 0.5]}
"reference.direction" = {values = ["cw", "ccw"]}
"controller.observer_gain" = {values = [0.0, 1.0]}
"""


# Lane schedules varied as a whole (grid and choice), with the change's duration.
SCHEDULES = """
[sweep]
base = "lane-change"
set = ["sim.t_final=1.2", "sim.dt=0.01"]
seed = 6
chunk_size = 3

[grid]
"maneuver.lanes" = {values = [[[0.2, 2.4], [0.7, 1.9]], [[0.3, 1.7]], []]}
"maneuver.lane_change_time" = {values = [0.3, 0.4]}

[random]
n = 2
"controller.observer_gain" = {dist = "choice", values = [0.0, 1.0]}
"""

# The ring exit (at about 2.5 s or 3.4 s on fig2's entry) from two rings.
EXIT = """
[sweep]
base = "exit"
set = ["sim.t_final=5", "sim.dt=0.01", "maneuver.exit_after=1"]
seed = 4
chunk_size = 4

[grid]
"maneuver.exit_angle" = {values = [1.5, 0.5]}
"maneuver.exit_ramp" = {values = [0.3, 1.2]}
"controller.observer_gain" = {values = [0.0, 1.0]}
"reference.rho" = {values = [2.0, 2.2]}
"""


@pytest.mark.parametrize(
    ("text", "size"),
    [(MIXED, 24), (GOVERNED_OBSERVED, 12), (LANES, 8), (SCHEDULES, 12), (EXIT, 16)],
    ids=["mixed", "gov", "lanes", "schedules", "exit"],
)
def test_every_accepted_row_replays(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, size: int
) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    rows = pq.read_table(out / "results.parquet").to_pydict()
    assert len(rows["run"]) == size
    assert set(rows["status"]) == {"ok"}
    if text is SCHEDULES:  # the schedule column holds what --set reads back
        assert rows["maneuver.lanes"][:4] == ["[[0.2, 2.4], [0.7, 1.9]]"] * 4
        assert rows["maneuver.lanes"][-1] == "[]"
    if text is EXIT:  # every row did leave the ring (a radius error of metres, not mm)
        assert min(rows["final_radius_error"]) > 0.3
    assert_rows_replay(spec, out, rows, range(size), capsys)
