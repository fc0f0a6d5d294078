"""Bad fleet input: one clear line each, naming the field (issue item 10)."""

from __future__ import annotations

import pytest

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.drivers.fleet_run import run_fleet
from ringnav.scenarios.loader import load_scenario

SHORT = ["sim.t_final=0.1"]


def _refusal(sets: list[str]) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        run_fleet(load_scenario("fleet-splay", [*SHORT, *sets]))
    assert "\n" not in str(info.value)
    return info.value


def test_no_robots() -> None:
    err = _refusal(["fleet.n=0"])
    assert err.field == "fleet.n"
    assert "must be >= 1" in str(err)


def test_more_robots_than_fit_names_n_and_rho() -> None:
    err = _refusal(["fleet.n=30", "fleet.start_annulus=[0.6, 30.0]"])
    assert err.field == "fleet.n"
    assert "reference.rho" in str(err)
    assert "at most 25 fit" in str(err)  # 2 pi 2 m / 0.5 m = 25.1
    assert str(err).startswith("fleet.n: 30 robots 0.5 m apart")


def test_a_margin_that_leaves_no_room_on_the_ring_is_named_in_the_line() -> None:
    # 5 footprints fit on the ring (5 x 0.3 m < 12.6 m); with a 5 m margin they do not
    err = _refusal(["fleet.margin=5"])
    assert err.field == "fleet.n"
    assert "fleet.margin 5.0 m" in str(err)
    assert "at most 1 fit (fewer robots, a smaller fleet.margin" in str(err)


def test_overlapping_starts() -> None:
    err = _refusal(["fleet.n=2", "fleet.start_annulus=[]", "fleet.start_seed=0",
                    "fleet.starts=[[3.0, 0.0, 0.0], [3.2, 0.1, 0.0]]"])  # fmt: skip
    assert err.field == "fleet.starts"
    assert "robots 0 and 1 start 0.224 m apart" in str(err)


def test_gaps_that_do_not_sum_to_a_full_turn() -> None:
    err = _refusal(["fleet.spacing=gaps", "fleet.gaps=[1.0, 1.0, 1.0, 1.0, 1.0]"])
    assert err.field == "fleet.gaps"
    assert "must sum to a full turn" in str(err)
    assert "got 5.000000 rad" in str(err)


def test_a_margin_that_makes_the_target_spacing_infeasible() -> None:
    gaps = "fleet.gaps=['pi/2', 'pi/2', 'pi/2', 'pi/2 - 0.1', 0.1]"
    err = _refusal(["fleet.spacing=gaps", gaps])
    assert err.field == "fleet.margin"
    assert "infeasible" in str(err)
    # the same gaps with the footprints alone (no margin, no filter) are accepted
    sc = load_scenario("fleet-splay", [*SHORT, "fleet.spacing=gaps", gaps, "fleet.margin=0",
                       "fleet.safety=false", "fleet.radius=0.09"])  # fmt: skip
    assert run_fleet(sc).trajectory.ok
    # and a filter setting without the filter does nothing: refused
    with pytest.raises(ConfigError, match=r"fleet\.barrier_rate: .*fleet\.safety"):
        run_fleet(sc.with_overrides({"fleet.barrier_rate": 5.0}))


def test_random_starts_need_their_region() -> None:
    err = _refusal(["fleet.start_annulus=[]"])
    assert err.field == "fleet.start_annulus"


def test_cli_prints_one_line_and_exits_2(
    tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["run", "fleet-splay", "--set", "fleet.n=0", "--out", f"{tmp_path}/o"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("ringnav: error: fleet.n:")
