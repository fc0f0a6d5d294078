"""The explorer's library side: controls parsed as ``--set``, the CLI's errors, the export."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.explore.model import (
    CONTROL_KEYS,
    Explorer,
    baseline_runs,
    entry_layer,
    envelope,
    export_toml,
    path_samples,
    run_view,
)
from ringnav.scenarios.loader import load_scenario


def test_controls_are_scenario_keys_and_start_unchanged() -> None:
    ex = Explorer.open("fig2")
    assert set(ex.texts) == set(CONTROL_KEYS)
    assert ex.overrides() == {}
    assert ex.texts["robot.theta0"] == repr(math.pi / 4)  # the file's "pi/4", parsed
    assert ex.scenario().values == load_scenario("fig2").values


def test_a_text_is_parsed_as_set_is() -> None:
    ex = Explorer.open("fig2").with_text("controller.k1", "1.5").with_text("robot.theta0", "pi/2")
    sc = ex.scenario()
    assert sc["controller.k1"] == 1.5
    assert sc["robot.theta0"] == pytest.approx(math.pi / 2, abs=0)
    assert sc.values == load_scenario("fig2", ["controller.k1=1.5", "robot.theta0=pi/2"]).values


@pytest.mark.parametrize(
    ("key", "text"),
    [
        ("reference.mu", "-1"),
        ("controller.k1", "abc"),
        ("disturbance.d1_amplitude", "0.3"),  # has no effect with kind = "none"
        ("reference.rho", "0"),
    ],
)
def test_bad_values_raise_the_cli_error(
    key: str, text: str, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    with pytest.raises(ConfigError) as info:
        Explorer.open("fig2").with_text(key, text).scenario()
    assert info.value.field == key
    code = main(["run", "fig2", "--set", f"{key}={text}", "--out", str(tmp_path / "o")])
    assert code == 2
    assert capsys.readouterr().err.strip() == f"ringnav: error: {info.value}"


def test_dragging_moves_the_reference_start_with_the_robot() -> None:
    base = Explorer.open("fig2")
    sc = base.start_moved(1.0, 3.5, 0.3).scenario()
    assert (sc["robot.x0"], sc["robot.y0"], sc["robot.theta0"]) == (1.0, 3.5, 0.3)
    # fig2's offset from the robot to the reference start (0.1, -0.02) m is kept
    assert sc["reference.x0"] == pytest.approx(1.1, abs=1e-12)
    assert sc["reference.y0"] == pytest.approx(3.48, abs=1e-12)
    view = run_view(sc)
    assert (view.series["x"][0], view.series["y"][0]) == (1.0, 3.5)
    assert view.metrics != run_view(base.scenario()).metrics


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= 1e-12 * max(1.0, abs(a))
    return a == b


@pytest.mark.parametrize(
    ("name", "texts"),
    [
        ("fig2", {"robot.x0": "1.2345678901234567", "controller.sign": "implicit"}),
        ("fig3", {"disturbance.kind": "none", "reference.v_max": "2.4"}),
        ("fig3", {"reference.direction": "ccw", "sim.dt": "0.002"}),
        ("fig4", {"robot.x0": "1.5"}),  # a circle reference
        ("lane-change", {}),  # a schedule of lanes: nested arrays
        ("exit", {"controller.k3": "10"}),
    ],
)
def test_export_round_trips_through_ringnav_run(
    name: str, texts: dict[str, str], tmp_path: Path
) -> None:
    ex = Explorer.open(name)
    for key, text in texts.items():
        ex = ex.with_text(key, text)
    sc = ex.scenario()
    page = run_view(sc).metrics
    path = tmp_path / "explored.toml"
    path.write_text(export_toml(sc))
    assert main(["run", str(path), "--out", str(tmp_path / "run"), "--no-figures", "--quiet"]) == 0
    cli = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert set(page) <= set(cli)  # metrics.json adds its units and provenance
    bad = {
        k: (page[k], cli[k])
        for k in page
        if not _same(page[k], cli[k] if cli[k] is not None else float("nan"))
    }
    assert not bad


def test_baselines_start_where_the_robot_starts() -> None:
    sc = Explorer.open("fig2").start_moved(0.5, -3.0, 2.0).with_text("sim.t_final", "3").scenario()
    paths = baseline_runs(sc, ("smc-circle-fair", "gvf", "pure-pursuit"))
    for name, path in paths.items():
        assert (path["x"][0], path["y"][0]) == (0.5, -3.0), name
        assert path["t"][-1] == pytest.approx(3.0)
        assert np.ptp(path["x"]) > 0.1, name  # it moved
    assert len(paths["gvf"]["t"]) == 301  # the path followers at 100 Hz


def test_entry_layer_runs_the_batch_engine_over_a_grid() -> None:
    sc = Explorer.open("fig2").with_text("sim.t_final", "8").scenario()
    layer = entry_layer(sc, "time_to_ring", n=5)
    assert layer.values.shape == (5, 5)
    assert np.isnan(layer.values[2, 2])  # the ring's centre is masked
    finite = layer.values[np.isfinite(layer.values)]
    assert finite.size >= 10  # some starts, heading away, need more than 8 s
    assert np.all((finite >= 0) & (finite <= 8.0))
    with pytest.raises(ConfigError, match="entry map metric"):
        entry_layer(sc, "bogus", n=5)


def test_explore_refuses_what_it_cannot_show(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["explore", "nosuch", "--no-browser"]) == 2
    assert capsys.readouterr().err.startswith("ringnav: error: scenario: unknown scenario")
    assert main(["explore", "fig1", "--no-browser"]) == 2
    assert "not a closed-loop run" in capsys.readouterr().err


def test_explore_refuses_a_bad_port_before_running(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["explore", "fig2", "--port", "70000", "--no-browser"]) == 2
    err = capsys.readouterr()
    assert err.err == (
        "ringnav: error: --port: 70000 is out of range; must be a TCP port in [0, 65535] "
        "(0 = any free port)\n"
    )
    assert "running" not in err.out


def test_the_page_gets_every_peak_and_the_whole_path() -> None:
    view = run_view(Explorer.open("fig2").scenario())
    s = view.series
    for name in ("v", "omega", "e1"):
        t, y = envelope(s["t"], s[name], buckets=700)
        assert len(y) <= 2 * 700 + 2
        assert y.max() == s[name].max()
        assert y.min() == s[name].min()
        assert np.all(np.diff(t) >= 0)  # in time order
        assert set(t) <= set(s["t"])  # samples of the run, not interpolated
    path = path_samples(s, points=2500)
    assert len(path["t"]) <= 2501
    assert (path["x"][0], path["x"][-1]) == (s["x"][0], s["x"][-1])
    t, y = envelope(s["t"][:100], s["v"][:100], buckets=700)  # short runs are sent whole
    assert len(t) == 100
