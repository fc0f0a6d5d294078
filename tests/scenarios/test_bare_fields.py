"""A model names its own fields bare; the scenario builders add the scenario key.

The same bad value raises ``k1: ...`` when the model is built directly and
``controller.k1: ...`` (with the same text) when it comes from a scenario file.
"""

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ringnav.controllers.base import InputLimits
from ringnav.controllers.gvf import GuidingVectorFieldController
from ringnav.controllers.law import SlidingModeController
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.core.errors import ConfigError, prefixed, renamed
from ringnav.core.faults import Faults
from ringnav.plants.diffdrive import DiffDriveParams
from ringnav.plants.disturbances import PiecewiseConstantRandom
from ringnav.plants.robot import DriveGeometry
from ringnav.references.ring import Ring
from ringnav.runtime.loop import RuntimeConfig
from ringnav.scenarios import load_scenario
from ringnav.scenarios.build import build_controller, build_disturbance, build_loop, build_sim
from ringnav.scenarios.build_robot import (
    build_params,
    build_robot,
    build_runtime_config,
    build_sensors,
)
from ringnav.scenarios.loader import Scenario
from ringnav.sensors.encoders import EncoderParams
from ringnav.sensors.imu import GyroParams
from ringnav.sim.loop import SimConfig

GAINS = {"k1": 1.0, "k2": 1.0, "k3": 1.0, "ks": 1.0}


@pytest.mark.parametrize(
    ("build", "field", "text"),
    [
        (lambda: SlidingModeGains(**{**GAINS, "k1": -1.0}), "k1", "must be > 0, got -1.0"),
        (
            lambda: SlidingModeController(gains=SlidingModeGains(**GAINS), sign="saturation"),
            "phi",
            "must be set (> 0, in m) when sign = 'saturation'",
        ),
        (lambda: InputLimits(max_v=0.0, max_omega=1.0), "max_v", "must be > 0, got 0.0"),
        (
            lambda: GuidingVectorFieldController(ring=Ring(rho=1.0), speed=-2.0, k_e=1.0, k_n=1.0),
            "speed",
            "must be > 0, got -2.0",
        ),
        (lambda: DiffDriveParams(friction=0.0), "friction", "must be > 0, got 0.0"),
        (lambda: DriveGeometry(wheel_radius=-0.1), "wheel_radius", "must be > 0, got -0.1"),
        (lambda: EncoderParams(counts_per_rev=0), "counts_per_rev", "must be > 0, got 0"),
        (lambda: GyroParams(rate=-5.0), "rate", "must be > 0, got -5.0"),
        (lambda: Faults(latency=-1.0), "latency", "must be >= 0, got -1.0"),
        (lambda: SimConfig(t_final=-1.0), "t_final", "must be > 0, got -1.0"),
        (
            lambda: SimConfig(t_final=1.0, dt=0.3),
            "t_final",
            "must be a whole number of control periods dt = 0.3, got 1.0",
        ),
        (
            lambda: RuntimeConfig(t_final=1.0, dt=0.02, max_gyro_gap=0.0),
            "max_gyro_gap",
            "must be > 0, got 0.0",
        ),
        (
            lambda: PiecewiseConstantRandom(bound=(0.1, 0.1), hold=0.0, seed=0, horizon=1.0),
            "hold",
            "must be > 0, got 0.0",
        ),
    ],
)
def test_a_model_names_its_field_bare(build: Callable[[], Any], field: str, text: str) -> None:
    with pytest.raises(ConfigError) as info:
        build()
    assert info.value.field == field
    assert str(info.value) == f"{field}: {text}"


def test_a_closed_loop_names_its_start_bare() -> None:
    loop = build_loop(load_scenario("fig2"))
    with pytest.raises(ConfigError, match=r"^theta0: must be finite, got \[inf\]$"):
        dataclasses.replace(loop, q0=np.array([0.0, 0.0, np.inf]))


def _scenario(tmp_path: Path, toml: str) -> Scenario:
    path = tmp_path / "bad.toml"
    path.write_text(toml)
    return load_scenario(str(path))


@pytest.mark.parametrize(
    ("toml", "build", "message"),
    [
        (
            '[scenario]\nbase = "fig2"\n[controller]\nk1 = -1.0\n',
            build_controller,
            "controller.k1: must be > 0, got -1.0",
        ),
        (
            '[scenario]\nbase = "fig2"\n[controller]\nobserver_gain = 1.0\n',
            build_controller,
            "controller.observer_gain: the drift observer needs controller.sign = 'implicit' "
            "(got 'explicit'); set it to 0 to turn it off",
        ),
        (
            '[scenario]\nbase = "exp6"\n[plant]\nfriction = 0.0\n',
            build_params,
            "plant.friction: must be > 0, got 0.0",
        ),
        (
            '[scenario]\nbase = "exp6"\n[plant]\nwheel_radius = -0.1\n',
            build_params,
            "plant.wheel_radius: must be > 0, got -0.1",
        ),
        (
            '[scenario]\nbase = "exp6"\n[sensors]\nencoder_cpr = 0\n',
            build_sensors,
            "sensors.encoder_cpr: must be > 0, got 0",
        ),
        (
            '[scenario]\nbase = "exp6"\n[sensors]\ngyro_rate = -5.0\n',
            build_sensors,
            "sensors.gyro_rate: must be > 0, got -5.0",
        ),
        (
            '[scenario]\nbase = "exp6"\n[sensors]\ngyro_rate = 300.0\n',
            build_robot,
            "sensors.gyro_rate: the sample period 1/300 s must be a whole number of physics "
            "steps plant.timestep = 0.001 s",
        ),
        (
            '[scenario]\nbase = "exp6"\n[runtime]\ncmd_vel_timeout = 0.0\n',
            build_runtime_config,
            "runtime.cmd_vel_timeout: must be > 0, got 0.0",
        ),
        (
            '[scenario]\nbase = "exp6"\n[estimator]\nmax_gyro_gap = 0.0\n',
            build_runtime_config,
            "estimator.max_gyro_gap: must be > 0, got 0.0",
        ),
        (
            '[scenario]\nbase = "fig2"\n[sim]\ndt = -1.0\n',
            build_sim,
            "sim.dt: must be > 0, got -1.0",
        ),
        (
            '[scenario]\nbase = "fig2"\n[sim]\ndt = 0.3\n',
            build_sim,
            "sim.t_final: must be a whole number of control periods sim.dt = 0.3, got 20.0",
        ),
        (
            '[scenario]\nbase = "fig3"\n[disturbance]\nkind = "random"\nhold = 0.0\n',
            build_disturbance,
            "disturbance.hold: must be > 0, got 0.0",
        ),
    ],
)
def test_a_scenario_names_the_full_key(
    tmp_path: Path, toml: str, build: Callable[[Scenario], Any], message: str
) -> None:
    if build is build_robot:  # it builds the MuJoCo replica: without it, the extra is named
        pytest.importorskip("mujoco")
    sc = _scenario(tmp_path, toml)
    with pytest.raises(ConfigError) as info:
        build(sc)
    assert str(info.value) == message
    assert info.value.field == message.partition(":")[0]


def test_prefixed_renames_fields_and_mentions() -> None:
    def refuse(field: str, text: str, *mentions: str) -> None:
        raise ConfigError(field, text, mentions=mentions)

    with pytest.raises(ConfigError) as info, prefixed("runtime", {"dt": "sim.dt"}):
        refuse("t_final", "must be a whole number of periods $dt = 0.02", "dt")
    assert str(info.value) == "runtime.t_final: must be a whole number of periods sim.dt = 0.02"
    with pytest.raises(ConfigError) as info, prefixed("sensors", {"rate": "gyro_rate"}):
        refuse("rate", "must be > 0, got 0")
    assert str(info.value) == "sensors.gyro_rate: must be > 0, got 0"
    # a whole key passes unchanged, and so does the text of a field it does not mention
    with pytest.raises(ConfigError) as info, prefixed("sensors"):
        refuse("plant.timestep", "costs $5")
    assert str(info.value) == "plant.timestep: costs $5"
    # renamed: only the listed fields
    with pytest.raises(ConfigError) as info, renamed({"kind": "plant.kind"}):
        refuse("kind", "needs the extra")
    assert str(info.value) == "plant.kind: needs the extra"
    with pytest.raises(ConfigError) as info, renamed({"kind": "plant.kind"}):
        refuse("scale", "must be 1")
    assert str(info.value) == "scale: must be 1"
