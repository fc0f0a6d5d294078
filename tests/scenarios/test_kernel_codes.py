"""A code that no kernel branch implements is refused, never run as another branch.

The kernels select a reference kind and a sign mode by an integer code. A kind or
a mode registered with a code that has no branch there would fall through to
another one (the VdP reference, the explicit sign) and report status ``ok``. The
packer, the batch engine, the single-run kernel and the fleet kernel's packer refuse it
instead.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ringnav.batch import layout as L
from ringnav.batch import simulate_batch
from ringnav.batch.single import packed, simulate_single
from ringnav.controllers import law
from ringnav.core.errors import ConfigError
from ringnav.dispatch import simulate
from ringnav.fleet.batch import pack_episode
from ringnav.references import registry
from ringnav.scenarios import load_scenario
from ringnav.scenarios import pack as pack_module
from ringnav.scenarios.build import build_loop, build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.pack import pack

SMOOTH = 4  # a free code: not 3, the kernels' implicit law with the drift observer


@pytest.fixture
def unbranched_sign(monkeypatch: pytest.MonkeyPatch) -> str:
    """A sign mode registered (a name and a code) without any branch."""
    monkeypatch.setitem(law.SIGN_CODES, "smooth", SMOOTH)
    monkeypatch.setattr(law, "SIGN_MODES", (*law.SIGN_MODES, "smooth"))
    return "smooth"


def test_the_registered_codes_have_branches() -> None:
    assert set(law.SIGN_CODES.values()) == set(L.KERNEL_SIGN_CODES)
    assert L.SIGN_OBSERVER not in L.KERNEL_SIGN_CODES
    assert L.SIGN_OBSERVER in L.KERNEL_SIGN_MODES


def test_pack_refuses_a_sign_mode_without_a_kernel_branch(unbranched_sign: str) -> None:
    assert pack_module._code("controller.sign", "explicit") == law.SIGN_EXPLICIT
    with pytest.raises(ConfigError, match=r"controller\.sign: 'smooth' is registered with sign "):
        pack_module._code("controller.sign", unbranched_sign)


def test_the_batch_engine_refuses_a_hand_made_unbranched_sign_code() -> None:
    inputs = pack(load_scenario("fig2", ["sim.t_final=0.05"]))
    assert simulate_batch(inputs, backend="numpy").status[0] == "ok"
    params = inputs.params.copy()
    params[:, L.SIGN_MODE] = SMOOTH
    bad = dataclasses.replace(inputs, params=params)
    with pytest.raises(ConfigError, match=r"controller\.sign: batch code\(s\) \[4\]"):
        simulate_batch(bad, backend="numpy")


def test_the_batch_engine_refuses_a_hand_made_unbranched_reference_code() -> None:
    inputs = pack(load_scenario("fig2", ["sim.t_final=0.05"]))
    params = inputs.params.copy()
    params[:, L.REF_KIND] = 9
    with pytest.raises(ConfigError, match=r"reference\.kind: batch code\(s\) \[9\]"):
        simulate_batch(dataclasses.replace(inputs, params=params), backend="numpy")


def test_single_runs_refuse_an_unbranched_sign_mode(unbranched_sign: str) -> None:
    sc = load_scenario("fig2", ["sim.t_final=0.05"])
    loop = build_loop(sc)
    assert packed(loop) is not None  # the kernel's engine check (without compiling it)
    smooth = dataclasses.replace(
        loop, controller=dataclasses.replace(loop.controller, sign="smooth")
    )
    # the kernel does not model it (it would run the explicit sign) ...
    assert packed(smooth) is None
    assert simulate_single(smooth, build_sim(sc)) is None
    with pytest.raises(ConfigError, match="the kernel does not model this loop"):
        simulate(smooth, build_sim(sc), engine="kernel")
    # ... and the numpy engine has no branch for it either (it ran the implicit sign)
    with pytest.raises(ConfigError, match=r"sign: 'smooth' is a registered sign mode with no"):
        simulate(smooth, build_sim(sc))


def test_pack_refuses_a_reference_kind_without_a_kernel_branch(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    circle = registry.reference_kind("circle")
    # a batch code without the kernel formulas (KernelKind) that implement it
    spiral = dataclasses.replace(circle, batch_code=7, kernel=None)
    monkeypatch.setitem(registry.REFERENCE_KINDS, "spiral", spiral)
    with pytest.raises(
        ConfigError, match=r"reference\.kind: 'spiral' is registered with batch_code 7"
    ):
        pack_module._code("reference.kind", "spiral")
    np.testing.assert_equal(pack_module._code("reference.kind", "circle"), L.REF_CIRCLE)
    # with its formulas the code is a kernel branch (the dispatch is the registry's)
    monkeypatch.setitem(
        registry.REFERENCE_KINDS, "spiral", dataclasses.replace(spiral, kernel=circle.kernel)
    )
    np.testing.assert_equal(pack_module._code("reference.kind", "spiral"), 7)


def test_the_fleet_kernel_refuses_an_unbranched_sign_mode(unbranched_sign: str) -> None:
    # The fleet's packer took the code as it was: the kernel ran 'smooth' as 'explicit'.
    setup = build_fleet(load_scenario("fleet-splay", ["sim.t_final=0.05"]))
    code = law.SIGN_CODES[setup.fleet.controller.sign]
    assert pack_episode(setup.fleet, setup.q0, setup.s0).params.sign_mode == code
    ctrl = dataclasses.replace(setup.fleet.controller, sign=unbranched_sign)
    smooth = dataclasses.replace(setup.fleet, controller=ctrl)
    with pytest.raises(ConfigError, match=r"controller\.sign: 'smooth' is registered with sign "):
        pack_episode(smooth, setup.q0, setup.s0)
