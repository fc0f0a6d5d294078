"""The bundled batch studies run end to end (quick versions) and say sensible things."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.studies.disturbance_bound import implied_bounds
from ringnav.studies.entry_map import entry_map


@pytest.mark.parametrize(
    ("name", "files"),
    [
        (
            "entry-map",
            [
                "entry_map.csv",
                "entry_map_toward-centre.png",
                "entry_map_along-ring.png",
                "entry_map_failures.png",
            ],
        ),
        ("disturbance-bound", ["disturbance_bound.csv", "disturbance_bound.png"]),
        ("gains", ["gains.csv", "gains.png"]),
    ],
)
def test_study_writes_data_and_figures(name: str, files: list[str], tmp_path: Path) -> None:
    out = tmp_path / name
    assert main(["study", name, "--out", str(out), "--quick", "--quiet"]) == 0
    for f in files:
        assert (out / f).stat().st_size > 0, f
    table = next(p for p in files if p.endswith(".csv"))
    with (out / table).open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows
    assert {"peak_abs_v", "status", "time_to_ring"} <= set(rows[0])


def test_entry_map_masks_the_centre_and_matches_heading_geometry() -> None:
    data = entry_map(n=5, t_final=2.0, backend="numpy")
    masked = data["masked"]
    assert masked.shape == (5, 5)
    assert masked[2, 2]
    assert int(masked.sum()) == 1
    for ref in ("vdp", "circle"):
        for h in ("toward-centre", "along-ring"):
            assert data["status"][ref][h][2, 2] == "masked"
            assert np.isnan(data["metrics"][ref][h]["peak_abs_v"][2, 2])
    # The VdP reference starts at the robot: no initial position error.
    cols = data["columns"]
    assert np.array_equal(cols["reference.x0"], cols["robot.x0"])


def test_unknown_study_exits_2(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as info:
        main(["study", "nope", "--out", str(tmp_path)])
    assert info.value.code == 2


def test_implied_bound_vanishes_without_disturbance_and_grows() -> None:
    D = np.array([0.0, 0.5, 1.0, 3.0])
    e1, s3 = implied_bounds(D, 0.8, 2.0, 12.5, 2.5)
    assert e1[0] == 0.0
    assert s3[0] == 0.0
    assert np.all(np.diff(e1) > 0)
    assert np.all(np.diff(s3) > 0)
    # With ks > D the sin(e3) bound is D / k3 (completing the square in (32)).
    assert s3[1] == pytest.approx(0.5 / 12.5)
