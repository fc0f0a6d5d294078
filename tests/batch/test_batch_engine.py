"""The batch engine equals the single-run engine member by member."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ringnav.batch import (
    METRICS,
    STATUS_DIVERGED,
    STATUS_INVALID,
    STATUS_OK,
    has_numba,
    simulate_batch,
)
from ringnav.batch import layout as L
from ringnav.core.errors import ConfigError
from ringnav.drivers.runner import RunResult, run
from ringnav.scenarios import load_scenario
from ringnav.scenarios.pack import pack, pack_scenarios

BACKENDS = [
    "numpy",
    "python",
    pytest.param("numba", marks=pytest.mark.skipif(not has_numba(), reason="numba not installed")),
]

T6 = "sim.t_final=6"  # past the 5 s window of the iae metrics
MEMBERS = [
    ("fig2", [T6]),
    ("fig3", [T6, "controller.sign=implicit"]),
    ("fig3", [T6, "controller.sign=saturation", "controller.phi=0.05"]),
    ("fig2", [T6, "reference.kind=circle", "reference.direction=ccw"]),
    ("fig2", [T6, "reference.kind=circle", "reference.phase=1.0", "controller.k2=3"]),
    (
        "fig2",
        [
            T6,
            "disturbance.kind=random",
            "disturbance.d1_amplitude=0.3",
            "disturbance.d2_amplitude=0.2",
            "disturbance.hold=0.37",
            "disturbance.seed=5",
            "controller.sign=implicit",
        ],
    ),
    # A stiff oscillator far from its ring: RK4 blows up, the run is marked diverged.
    ("fig2", [T6, "reference.eps=100", "reference.x0=30", "reference.y0=1"]),
    ("fig2", [T6, "robot.x0=-1", "robot.y0=2.5", "robot.theta0=2", "reference.direction=ccw"]),
    # The speed governor: both bounds, one bound, from far away, counter-clockwise.
    ("fig2", [T6, "reference.v_max=1.5", "reference.omega_max=2.0"]),
    ("fig3", [T6, "reference.omega_max=1.2", "controller.sign=implicit"]),
    ("fig2", [T6, "reference.v_max=0.8", "reference.x0=6", "robot.x0=6.1", "robot.y0=0"]),
    ("fig2", [T6, "reference.v_max=1.1", "reference.direction=ccw", "controller.sign=saturation"]),
    # The drift observer of the implicit law, alone and with the governor.
    ("fig3", [T6, "controller.sign=implicit", "controller.observer_gain=1"]),
    ("fig3", [T6, "controller.sign=implicit", "controller.observer_gain=0.5", "reference.v_max=1"]),
    # Lane changes: one, two with the observer counter-clockwise, the most the kernels hold.
    ("lane-change", [T6, "maneuver.lanes=[[1.0, 2.5]]", "maneuver.lane_change_time=2"]),
    (
        "lane-change",
        [
            T6,
            "maneuver.lanes=[[0.5, 2.6], [3.0, 1.8]]",
            "maneuver.lane_change_time=1.5",
            "reference.direction=ccw",
            "controller.observer_gain=1",
        ],
    ),
    (
        "fig2",
        [
            T6,
            "maneuver.lanes=[[0.2, 1.5], [1.5, 2.2], [3, 2.8], [4.5, 2.4]]",
            "maneuver.lane_change_time=1",
            "controller.sign=saturation",
            "controller.phi=0.05",
        ],
    ),
    # The ring exit: alone, after lane changes with the observer, counter-clockwise.
    ("exit", [T6, "maneuver.exit_after=2"]),
    (
        "exit",
        [
            T6,
            "maneuver.exit_angle=1.5",
            "maneuver.exit_after=1",
            "maneuver.exit_ramp=0.5",
            "maneuver.lanes=[[0.5, 2.5]]",
            "maneuver.lane_change_time=1",
            "controller.observer_gain=1",
        ],
    ),
    ("exit", [T6, "maneuver.exit_angle=-2", "reference.direction=ccw", "controller.sign=explicit"]),
]


@pytest.fixture(scope="module")
def single_runs() -> list[RunResult]:
    out = []
    for name, sets in MEMBERS:
        with np.errstate(all="ignore"):
            out.append(run(load_scenario(name, sets)))
    return out


@pytest.fixture(scope="module")
def singles(single_runs: list[RunResult]) -> list[dict[str, object]]:
    return [r.metrics for r in single_runs]


@pytest.fixture(scope="module")
def batch_inputs():  # type: ignore[no-untyped-def]
    return pack_scenarios([load_scenario(name, sets) for name, sets in MEMBERS])


@pytest.fixture(scope="module")
def batch_of(batch_inputs):  # type: ignore[no-untyped-def]
    """``batch_of(backend)``: the batch run of :data:`MEMBERS` on that backend, run once."""
    runs: dict[str, object] = {}

    def run_on(backend: str):  # type: ignore[no-untyped-def]
        if backend not in runs:
            runs[backend] = simulate_batch(batch_inputs, backend=backend)
        return runs[backend]

    return run_on


def _close(a: object, b: object) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    fa, fb = float(a), float(b)  # type: ignore[arg-type]
    if math.isnan(fa) or math.isnan(fb):
        return math.isnan(fa) and math.isnan(fb)
    return abs(fa - fb) <= 1e-12


@pytest.mark.parametrize("backend", BACKENDS)
def test_batch_equals_single_run(backend, singles, single_runs, batch_of) -> None:  # type: ignore[no-untyped-def]
    result = batch_of(backend)
    assert result.backend == backend
    for i, single in enumerate(singles):
        got = result.member_metrics(i)
        for key, want in single.items():
            assert _close(got[key], want), (i, key, got[key], want)
    for i, r in enumerate(single_runs):
        tr = r.trajectory
        half = (tr.t.size - 1) // 2
        if tr.ok:
            want = np.max(np.abs(tr.e1[half:]))
            assert abs(result.column("ultimate_abs_e1")[i] - want) <= 1e-12
            want = np.max(np.abs(np.sin(tr.e3[half:])))
            assert abs(result.column("ultimate_abs_sin_e3")[i] - want) <= 1e-12
    assert list(result.status).count(STATUS_DIVERGED) == 1
    assert result.status[6] == STATUS_DIVERGED


@pytest.mark.parametrize("backend", BACKENDS)
def test_final_state_equals_single_run(backend, single_runs, batch_of) -> None:  # type: ignore[no-untyped-def]
    result = batch_of(backend)
    for i in (0, 1, 2, 3, 5, 7, 14, 15, 16):
        traj = single_runs[i].trajectory
        assert abs(traj.x[-1] - result.final[i, 0]) <= 1e-12
        assert abs(traj.y[-1] - result.final[i, 1]) <= 1e-12
        assert abs(math.remainder(traj.theta[-1] - result.final[i, 2], 2 * math.pi)) <= 1e-12


@pytest.mark.parametrize("backend", BACKENDS)
def test_divergence_does_not_spoil_others(backend, batch_inputs) -> None:  # type: ignore[no-untyped-def]
    short = [load_scenario(name, [*sets, "sim.t_final=1"]) for name, sets in MEMBERS]
    together = simulate_batch(pack_scenarios(short), backend=backend)
    keep = [0, 1, 7]
    alone = simulate_batch(pack_scenarios([short[i] for i in keep]), backend=backend)
    assert together.status[6] == STATUS_DIVERGED
    np.testing.assert_array_equal(together.metrics[keep], alone.metrics)
    assert set(alone.status) == {STATUS_OK}


def test_lane_schedules_the_kernels_do_not_hold_are_marked_invalid() -> None:
    base = load_scenario("lane-change", ["sim.t_final=0.5", "maneuver.lane_change_time=0.05"])
    five = [[0.1, 2.1], [0.2, 2.2], [0.3, 2.3], [0.4, 2.4], [0.5, 2.5]]
    close = [[0.1, 2.1], [0.12, 2.2]]  # less than lane_change_time apart
    res = simulate_batch(pack(base, {"maneuver.lanes": [five, five[:4], close]}), backend="numpy")
    assert list(res.status) == [STATUS_INVALID, STATUS_OK, STATUS_INVALID]
    assert "at most 4 lane changes" in res.errors[0]
    assert res.errors[2].startswith("maneuver.lanes: lane changes must start")
    assert res.errors[1] == ""


def test_exits_the_reference_model_refuses_are_marked_invalid() -> None:
    base = load_scenario("exit", ["sim.t_final=0.5"])
    cols = {"maneuver.exit_ramp": [0.0, 1.0, 1.0], "reference.kind": ["vdp", "vdp", "circle"]}
    res = simulate_batch(pack(base, cols), backend="numpy")
    assert list(res.status) == [STATUS_INVALID, STATUS_OK, STATUS_INVALID]
    assert res.errors[0] == "maneuver.exit_ramp: must be > 0, got 0.0"
    assert res.errors[2].startswith("maneuver.exit_angle: exits need reference.kind = 'vdp'")


def test_invalid_member_is_marked_not_raised() -> None:
    base = load_scenario("fig2", ["sim.t_final=0.5"])
    xs = np.array([1.0, 0.0, -2.0])
    res = simulate_batch(
        pack(base, {"robot.x0": xs, "reference.x0": xs, "reference.y0": np.zeros(3)}),
        backend="numpy",
    )
    assert list(res.status) == [STATUS_OK, STATUS_INVALID, STATUS_OK]
    assert "ring centre" in res.errors[1]
    assert np.all(np.isnan(res.metrics[1]))
    assert np.all(np.isfinite(res.column("peak_abs_v")[[0, 2]]))


def test_user_function_disturbance_is_refused() -> None:
    base = load_scenario("fig2", ["disturbance.kind=function", "disturbance.function=math:sin"])
    with pytest.raises(ConfigError, match="is not modelled by the batch engine"):
        pack(base)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("sim.dt", [1e-3, 2e-3], "cannot vary per member"),
        ("robot.x0", [1.0, 2.0, 3.0], "one value per member"),
        ("robot.x0", [1.0, float("nan")], "finite"),
        ("nope.x", [1.0, 2.0], "unknown section"),
    ],
)
def test_bad_columns(field: str, value: list[float], match: str) -> None:
    base = load_scenario("fig2")
    cols = {field: np.array(value)}
    if field == "robot.x0" and len(value) == 3:
        cols["robot.y0"] = np.zeros(2)
    with pytest.raises(ConfigError, match=match):
        pack(base, cols)


def test_bad_gain_marks_member_invalid() -> None:
    base = load_scenario("fig2", ["sim.t_final=0.2"])
    res = simulate_batch(pack(base, {"controller.ks": np.array([1.0, -1.0])}), backend="numpy")
    assert list(res.status) == [STATUS_OK, STATUS_INVALID]
    assert res.errors[1].startswith("controller.ks: must be > 0")


def test_unknown_backend() -> None:
    with pytest.raises(ConfigError, match="backend"):
        simulate_batch(pack(load_scenario("fig2")), backend="gpu")  # type: ignore[arg-type]


def test_metric_names_match_metrics_json() -> None:
    single = run(load_scenario("fig2", ["sim.t_final=0.1"])).metrics
    extra = {"diverged_at", "ultimate_abs_e1", "ultimate_abs_sin_e3"}
    assert (set(METRICS) - extra) | {"status"} == set(single)


@pytest.mark.skipif(not has_numba(), reason="numba not installed")
@settings(max_examples=15, deadline=None)
@given(
    x0=st.floats(-3, 3),
    y0=st.floats(-3, 3),
    th=st.floats(-math.pi, math.pi),
    sign=st.sampled_from(["explicit", "implicit", "saturation"]),
    kind=st.sampled_from(["vdp", "circle"]),
    dist=st.sampled_from(["none", "sinusoid", "random"]),
)
def test_compiled_equals_numpy(
    x0: float, y0: float, th: float, sign: str, kind: str, dist: str
) -> None:
    base = load_scenario("fig3", ["sim.t_final=0.3", "disturbance.d1_amplitude=0.2"])
    cols = {
        "robot.x0": np.array([x0, -x0]),
        "robot.y0": np.array([y0, 0.5]),
        "robot.theta0": np.array([th, 0.0]),
        "reference.x0": np.array([x0 + 0.1, -x0 + 0.1]),
        "reference.y0": np.array([y0, 0.5]),
        "controller.sign": np.array([sign, sign]),
        "reference.kind": np.array([kind, kind]),
        "disturbance.kind": np.array([dist, dist]),
    }
    inputs = pack(base, cols)
    a = simulate_batch(inputs, backend="numba")
    b = simulate_batch(inputs, backend="numpy")
    np.testing.assert_allclose(a.metrics, b.metrics, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.final, b.final, rtol=0, atol=1e-12)
    assert list(a.status) == list(b.status)


@pytest.mark.parametrize("code", [2, 7])
def test_a_kind_with_a_code_no_kernel_implements_is_refused_when_packed(
    monkeypatch: pytest.MonkeyPatch, code: int
) -> None:
    """A registered kind whose ``batch_code`` no kernel branch implements once ran as the
    VdP reference with status ``ok`` (peak |v| 4.503 where its single run gave 4.613)."""
    from ringnav.references.registry import REFERENCE_KINDS, ReferenceKind

    vdp = REFERENCE_KINDS["vdp"]
    kind = ReferenceKind(build=vdp.build, start=vdp.start, batch_code=code)
    monkeypatch.setitem(REFERENCE_KINDS, "mykind", kind)
    sc = load_scenario("fig2", ["sim.t_final=1", "reference.kind=mykind"])
    with pytest.raises(
        ConfigError,
        match=rf"'mykind' is registered with batch_code {code}, which no batch kernel",
    ):
        pack_scenarios([sc])
    # the kernels themselves refuse a hand-made row with such a code
    inputs = pack_scenarios([load_scenario("fig2", ["sim.t_final=1"])])
    inputs.params[0, L.REF_KIND] = 7
    for backend in ("numpy", "python"):
        with pytest.raises(
            ConfigError, match=r"batch code\(s\) \[7\] are implemented by no kernel"
        ):
            simulate_batch(inputs, backend=backend)  # type: ignore[arg-type]
