"""The page's Python side on a Bokeh document, without a browser (needs the explore extra)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import pytest

pytest.importorskip("bokeh")

from bokeh.document import Document

from ringnav.explore.app import CONTROL_GROUPS, ExplorerPage
from ringnav.explore.model import CONTROL_KEYS, Explorer


@pytest.fixture
def page() -> Iterator[Any]:
    with ThreadPoolExecutor(max_workers=1) as pool:
        yield ExplorerPage(Document(), Explorer.open("fig2"), pool)


def test_every_control_is_shown_once() -> None:
    shown = [k for _, keys in CONTROL_GROUPS for k in keys]
    assert sorted(shown) == sorted(CONTROL_KEYS)


def test_a_drag_moves_the_start_and_keeps_the_heading(page: Any) -> None:
    theta = page.scenario["robot.theta0"]
    page.start.data = {"x": [1.0], "y": [3.0]}
    assert (page.scenario["robot.x0"], page.scenario["robot.y0"]) == (1.0, 3.0)
    assert page.scenario["robot.theta0"] == theta
    assert page.inputs["robot.x0"].value == "1.0"
    assert page.traj.data["x"][0] == 1.0
    hx, hy = page.handle.data["x"][0], page.handle.data["y"][0]
    assert math.atan2(hy - 3.0, hx - 1.0) == pytest.approx(theta)


def test_the_handle_turns_the_start_and_an_echo_does_not(page: Any) -> None:
    x, y = page.scenario["robot.x0"], page.scenario["robot.y0"]
    old = (page.handle.data["x"][0], page.handle.data["y"][0])
    page.handle.data = {"x": [old[0]], "y": [old[1]], "angle": [0.0]}  # sent back by the browser
    assert page.scenario["robot.theta0"] == pytest.approx(math.pi / 4)
    page.handle.data = {"x": [x], "y": [y + 1.0], "angle": [0.0]}  # dragged above the start
    assert page.scenario["robot.theta0"] == pytest.approx(math.pi / 2)
    assert (page.scenario["robot.x0"], page.scenario["robot.y0"]) == (x, y)


def test_a_bad_value_is_shown_and_the_last_run_kept(page: Any) -> None:
    before = dict(page.metrics.data)
    page.inputs["sim.dt"].value = "1e-7"
    message = page.errors["sim.dt"].text
    assert message.startswith("ringnav: error: sim.t_final: 20.0 s at sim.dt = 1e-07")
    assert page.errors["sim.t_final"].text == message  # the field the error names
    assert page.metrics.data == before
    page.inputs["sim.dt"].value = "0.002"
    assert page.errors["sim.dt"].text == ""
    assert page.scenario["sim.dt"] == 0.002
    assert len(page.series.data["t_v"]) <= 2 * 700 + 2


def test_overlays_are_computed_off_the_callback_and_drawn(page: Any, monkeypatch: Any) -> None:
    done: list[Any] = []
    monkeypatch.setattr(page.doc, "add_next_tick_callback", done.append)
    page.inputs["sim.t_final"].value = "6"
    page.baselines.active = [1]  # guiding vector field
    page.entry_on.active = [0]
    page.entry_metric.value = "time_to_ring"
    page.executor.shutdown(wait=True)  # let the worker finish what was asked
    assert done, "the worker handed nothing back to the document"
    for callback in done:
        callback()  # the newest request wins, older ones are dropped
    gvf = page.base_src["gvf"].data
    assert (gvf["x"][0], gvf["y"][0]) == (page.scenario["robot.x0"], page.scenario["robot.y0"])
    assert len(page.base_src["smc-circle-fair"].data["x"]) == 0  # not asked for
    image = page.entry.data["image"][0]
    assert image.shape == (21, 21)
    assert page.colour_bar.visible
    assert page.entry_r.glyph.color_mapper is page.mappers["time_to_ring"]
    assert "entry map of 441 starts" in page.overlay_status.text


def test_user_values_reach_the_page_as_text(page: Any) -> None:
    """Every Div that can quote a typed value shows text, never HTML."""
    from ringnav.core.errors import ConfigError

    payload = "<img src=x onerror=alert(1)>"
    page.inputs["controller.k1"].value = payload
    assert payload in page.errors["controller.k1"].text
    assert payload in page.status.text
    page._overlay_error(page.generation, ConfigError("controller.k1", f"got {payload!r}"))
    assert payload in page.overlay_status.text
    quoting = [*page.errors.values(), page.status, page.overlay_status]
    assert all(div.render_as_text for div in quoting)
    # The metrics table is HTML: each value in it is escaped.
    page._show(dataclasses.replace(page.view, metrics={**page.view.metrics, "status": payload}))
    assert "<td style='text-align:right'>&lt;img src=x onerror=alert(1)&gt;</td>" in page.table.text
