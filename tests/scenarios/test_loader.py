import math
from pathlib import Path

import pytest

from ringnav.core.errors import ConfigError
from ringnav.scenarios import build_loop, build_sim, bundled_names, load_scenario, parse_assignment
from ringnav.scenarios.schema import to_number

REQUIRED_KEYS = [
    "reference.kind",
    "reference.mu",
    "reference.eps",
    "reference.rho",
    "reference.direction",
    "reference.x0",
    "reference.y0",
    "robot.x0",
    "robot.y0",
    "robot.theta0",
    "controller.k1",
    "controller.k2",
    "controller.k3",
    "controller.ks",
    "disturbance.kind",
    "sim.t_final",
    "sim.dt",
]


def test_bundled_scenarios_exist_and_load() -> None:
    names = bundled_names()
    for name in ("fig1", "fig2", "fig3", "fig4", "fig4-fair"):
        assert name in names
        assert load_scenario(name).get("scenario.description")


@pytest.mark.parametrize("key", REQUIRED_KEYS)
def test_issue_keys_exist_and_are_settable(key: str) -> None:
    value = {
        "reference.kind": "circle",
        "reference.direction": "ccw",
        "disturbance.kind": "sinusoid",
        "sim.t_final": 4.0,
        "sim.dt": 0.002,
    }.get(key, 0.625)
    sc = load_scenario("fig2", [f"{key}={value}"])
    assert sc[key] == value


def test_pi_expressions_and_numbers() -> None:
    assert to_number("f", "pi/4") == pytest.approx(math.pi / 4)
    assert to_number("f", "-3*pi/2") == pytest.approx(-1.5 * math.pi)
    assert to_number("f", 2) == 2.0
    for bad in ("abc", "pi**2", "__import__('os')", True, "1/0", [1]):
        with pytest.raises(ConfigError, match=r"^f:"):
            to_number("f", bad)


def test_set_parses_toml_literals_or_bare_strings() -> None:
    assert parse_assignment("sim.dt=0.01") == ("sim.dt", 0.01)
    assert parse_assignment("reference.direction=ccw") == ("reference.direction", "ccw")
    assert parse_assignment('reference.direction="ccw"') == ("reference.direction", "ccw")
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        parse_assignment("sim.dt")


@pytest.mark.parametrize(
    ("assignment", "field", "text"),
    [
        ("reference.rho=-1", "reference.rho", "must be > 0"),
        ("reference.mu=abc", "reference.mu", "must be a number"),
        ("reference.direction=up", "reference.direction", "'cw', 'ccw'"),
        ("reference.kind=spline", "reference.kind", "'vdp', 'circle'"),
        ("robot.z0=1", "robot.z0", "unknown key"),
        ("wheels.r=1", "wheels.r", "unknown section"),
        ("controller.ks=0", "controller.ks", "must be > 0"),
        ("controller.k2=-3", "controller.k2", "must be > 0"),
        ("sim.dt=0", "sim.dt", "must be > 0"),
        ("sim.dt=0.003", "sim.t_final", "whole number of control periods"),
        ("sim.t_final=nan", "sim.t_final", "finite"),
        ("disturbance.seed=1.5", "disturbance.seed", "integer"),
    ],
)
def test_every_validation_error_names_its_field(assignment: str, field: str, text: str) -> None:
    def load_and_build() -> None:
        sc = load_scenario("fig2", [assignment])
        build_loop(sc)
        build_sim(sc)

    with pytest.raises(ConfigError) as info:
        load_and_build()
    assert info.value.field == field
    assert text in str(info.value)


def test_reference_at_centre_is_refused() -> None:
    sc = load_scenario("fig2", ["reference.x0=0", "reference.y0=0"])
    with pytest.raises(ConfigError, match="unstable equilibrium"):
        build_loop(sc)


def test_user_file_unknown_key_missing_key_and_base(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\nx0 = 1\nspeed = 3\n")
    with pytest.raises(ConfigError, match=r"robot\.speed: unknown key"):
        load_scenario(str(bad))
    partial = tmp_path / "partial.toml"
    partial.write_text("[reference]\nmu = 1\nrho = 2\nx0 = 1\ny0 = 0\n[sim]\nt_final = 1\n")
    with pytest.raises(ConfigError, match=r"robot\.x0: is required"):
        build_loop(load_scenario(str(partial)))
    child = tmp_path / "child.toml"
    child.write_text('[scenario]\nbase = "fig3"\n[controller]\nks = 3.0\n')
    sc = load_scenario(str(child))
    assert sc["controller.ks"] == 3.0
    assert sc["disturbance.kind"] == "sinusoid"
    assert sc.name == "child"
    assert sc.paper == {}
    with pytest.raises(ConfigError, match="unknown scenario"):
        load_scenario("no-such-scenario")
    with pytest.raises(ConfigError, match="no such file"):
        load_scenario(str(tmp_path / "missing.toml"))
    broken = tmp_path / "broken.toml"
    broken.write_text("[robot\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_scenario(str(broken))


def test_fig3_inherits_model_but_not_paper_numbers() -> None:
    sc = load_scenario("fig3")
    assert sc["controller.k3"] == 12.5
    assert sc.paper == {}
    assert load_scenario("fig2").paper == {"peak_abs_v": 4.0, "peak_abs_omega": 6.0}


def test_unreadable_scenario_files_are_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "latin1.toml"
    bad.write_bytes("[scenario]\ndescription = 'caf\xe9'\n".encode("latin-1"))
    with pytest.raises(ConfigError, match=r"scenario: .*latin1\.toml is not UTF-8"):
        load_scenario(str(bad))
    folder = tmp_path / "dir.toml"
    folder.mkdir()
    with pytest.raises(ConfigError, match=r"scenario: "):
        load_scenario(str(folder))


def test_huge_pi_expressions_are_refused_not_a_recursion_error() -> None:
    long = "+".join(["pi"] * 100_000)
    with pytest.raises(ConfigError, match=r"robot\.theta0: .*at most 200 characters"):
        load_scenario("fig2", [f"robot.theta0='{long}'"])
    nested = "(" * 90 + "pi" + ")" * 90
    assert load_scenario("fig2", [f"robot.theta0='{nested}'"]).get("robot.theta0") == pytest.approx(
        3.141592653589793
    )
