"""The explorer page: a Bokeh document whose Python callbacks run the library.

Every number drawn comes from :mod:`ringnav.explore.model` (``ringnav.drivers.runner.run``,
the benchmark's methods, the batch engine). The only JavaScript is the page's
own mechanics: the time cursor indexes the series the server sent, the play
button moves the slider, the export button saves the TOML text the server wrote.
"""

from __future__ import annotations

import html
import math
import time
from collections.abc import Callable
from concurrent.futures import Executor
from functools import partial
from typing import Any

import numpy as np
from bokeh.document import Document
from bokeh.layouts import column, row
from bokeh.models import (
    Button,
    CheckboxGroup,
    ColorBar,
    ColumnDataSource,
    CustomJS,
    DataRange1d,
    Div,
    Legend,
    LinearAxis,
    LinearColorMapper,
    LogColorMapper,
    PointDrawTool,
    Range1d,
    Select,
    Slider,
    TextInput,
)
from bokeh.plotting import figure

from ringnav.core.errors import ConfigError
from ringnav.explore.model import (
    BASELINES,
    CONTROLS,
    ENTRY_METRICS,
    EntryLayer,
    Explorer,
    RunView,
    baseline_runs,
    entry_layer,
    export_toml,
    path_samples,
    run_view,
    time_samples,
)
from ringnav.scenarios.loader import Scenario
from ringnav.scenarios.schema import key_for

#: Colours of the baselines' overlays (colour-blind safe, Okabe-Ito).
BASELINE_COLOURS = ("#D55E00", "#009E73", "#CC79A7")
#: The controls, grouped as the scenario file's sections are.
CONTROL_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "Reference: modified Van der Pol",
        ("reference.mu", "reference.eps", "reference.rho", "reference.direction"),
    ),
    (
        "Controller (26)-(27)",
        ("controller.k1", "controller.k2", "controller.k3", "controller.ks", "controller.sign"),
    ),
    ("Simulation", ("sim.dt", "sim.t_final")),
    ("Speed governor", ("reference.v_max", "reference.omega_max")),
    (
        "Disturbance (matched)",
        (
            "disturbance.kind",
            "disturbance.d1_amplitude",
            "disturbance.d1_frequency",
            "disturbance.d2_amplitude",
            "disturbance.d2_frequency",
        ),
    ),
    ("Start pose (or drag it)", ("robot.x0", "robot.y0", "robot.theta0")),
)
#: Width of a control, px.
WIDGET_WIDTH = 190
#: Length of the heading handle, as a fraction of the ring radius.
HANDLE = 0.35
#: Metrics in the table, with their units.
SHOWN_METRICS: tuple[tuple[str, str], ...] = (
    ("peak_abs_v", "peak |v| (m/s)"),
    ("peak_abs_omega", "peak |omega| (rad/s)"),
    ("peak_pos_error", "peak position error (m)"),
    ("time_to_ring", "time to ring (s)"),
    ("final_radius_error", "final radius error (m)"),
    ("iae_pos_5s", "IAE position, first 5 s (m s)"),
    ("status", "status"),
)

_CURSOR_JS = """
const t = traj.data.t, n = t.length;
if (n == 0) { return; }
const tv = slider.value;
let lo = 0, hi = n - 1;
while (lo < hi) {
  const mid = (lo + hi) >> 1;
  if (t[mid] < tv) { lo = mid + 1; } else { hi = mid; }
}
const d = traj.data;
cursor.data = {x: [d.x[lo]], y: [d.y[lo]], x_r: [d.x_r[lo]], y_r: [d.y_r[lo]],
               angle: [d.theta[lo] - Math.PI / 2]};
tcursor.data = {t: [t[lo]]};
"""

_PLAY_JS = """
if (window._rn_play) { clearInterval(window._rn_play); window._rn_play = null;
  button.label = "▶ play"; return; }
if (slider.value >= slider.end) { slider.value = slider.start; }
const step = (slider.end - slider.start) / 200;
button.label = "❚❚ pause";
window._rn_play = setInterval(() => {
  const next = Math.min(slider.value + step, slider.end);
  slider.value = next;
  if (next >= slider.end) { clearInterval(window._rn_play); window._rn_play = null;
    button.label = "▶ play"; }
}, 40);
"""

_EXPORT_JS = """
const text = exported.data.text[0], name = exported.data.name[0];
const blob = new Blob([text], {type: "application/toml"});
const a = document.createElement("a");
a.href = URL.createObjectURL(blob); a.download = name;
document.body.appendChild(a); a.click(); a.remove();
"""

#: Counts redraws after new data (read by the browser tests and the latency benchmark).
_DRAWN_JS = """
window.ringnav_updates = (window.ringnav_updates || 0) + 1;
const k = window.ringnav_updates;
requestAnimationFrame(() => requestAnimationFrame(() => {
  window.ringnav_drawn = {count: k, at: performance.now()};
}));
"""


def css_name(key: str) -> str:
    """The CSS class of a control: ``reference.mu`` -> ``rn-reference-mu``."""
    return "rn-" + key.replace(".", "-").replace("_", "-")


class ExplorerPage:
    """One browser tab: its controls, figures and the last valid run."""

    def __init__(self, doc: Document, explorer: Explorer, executor: Executor) -> None:
        self.doc = doc
        self.explorer = explorer
        self.executor = executor
        self.scenario: Scenario = explorer.scenario()
        self.view: RunView = run_view(self.scenario)
        self.generation = 0
        self._syncing = False
        self._placed: list[tuple[float, float]] = []
        self._build()
        self._show(self.view)
        self._request_overlays()

    # -- layout ------------------------------------------------------------------------
    def _build(self) -> None:
        self._sources()
        plane = self._plane()
        err, inputs, lyap = self._time_plots()
        play = self._timeline()
        centre = column(
            row(plane, self._side()),
            row(self.slider, play),
            row(err, inputs, lyap),
        )
        self.doc.title = f"ringnav explore: {self.explorer.base.name}"
        self.doc.add_root(row(self._controls(), centre, name="root"))
        self.doc.add_root(self.metrics)  # the exact values, for tools reading the page

    def _sources(self) -> None:
        """The page's data: the run's series, the drag handles, metrics and overlays."""
        self.traj = ColumnDataSource(path_samples(self.view.series), name="trajectory")
        self.series = ColumnDataSource(time_samples(self.view.series), name="series")
        self.ring_src = ColumnDataSource({"x": [], "y": []})
        self.start = ColumnDataSource({"x": [0.0], "y": [0.0]}, name="start")
        self.handle = ColumnDataSource({"x": [0.0], "y": [0.0], "angle": [0.0]}, name="handle")
        self.arrow = ColumnDataSource({"x": [0.0, 0.0], "y": [0.0, 0.0]})
        self.cursor = ColumnDataSource({"x": [], "y": [], "x_r": [], "y_r": [], "angle": []})
        self.metrics = ColumnDataSource(
            {"metric": [], "label": [], "value": [], "shown": []}, name="metrics"
        )
        self.exported = ColumnDataSource({"text": [""], "name": [""]}, name="exported")
        self.entry = ColumnDataSource({"image": [], "x": [], "y": [], "dw": [], "dh": []})
        self.base_src = {
            name: ColumnDataSource({"x": [], "y": []}, name=f"baseline:{name}")
            for name, _ in BASELINES
        }
        self.tcursor = ColumnDataSource({"t": [0.0]})

    def _plane(self) -> Any:
        """The plane figure: ring, reference, robot, baselines, entry map and drag handles."""
        plane = figure(
            name="plane",
            title="Robot path in the plane: drag the yellow dot to move the start, "
            "the arrow's head to turn it",
            x_axis_label="x [m]",
            y_axis_label="y [m]",
            frame_width=560,
            frame_height=560,
            match_aspect=True,
            tools="pan,wheel_zoom,reset,save",
            x_range=Range1d(-6.0, 6.0),
            y_range=Range1d(-6.0, 6.0),
        )
        self.plane = plane
        # Peaks of |omega| span decades over the grid: a log scale shows the ring's basin.
        self.mappers = {
            "peak_abs_omega": LogColorMapper(palette="Viridis256", nan_color=(0, 0, 0, 0)),
            "time_to_ring": LinearColorMapper(palette="Viridis256", nan_color=(0, 0, 0, 0)),
        }
        self.mapper = self.mappers["peak_abs_omega"]
        self.entry_r = entry_r = plane.image(
            image="image",
            x="x",
            y="y",
            dw="dw",
            dh="dh",
            source=self.entry,
            color_mapper=self.mapper,
            alpha=0.55,
        )
        self.colour_bar = ColorBar(color_mapper=self.mapper, title="entry map", visible=False)
        plane.add_layout(self.colour_bar, "right")
        ring_r = plane.line("x", "y", source=self.ring_src, color="#BBBBBB", line_width=7)
        ref_r = plane.line(
            "x_r", "y_r", source=self.traj, color="#888888", line_dash="dashed", line_width=1.5
        )
        robot_r = plane.line("x", "y", source=self.traj, color="#0072B2", line_width=2)
        base_r = [
            plane.line(
                "x", "y", source=self.base_src[name], color=colour, line_width=1.5, alpha=0.9
            )
            for (name, _), colour in zip(BASELINES, BASELINE_COLOURS, strict=True)
        ]
        plane.line("x", "y", source=self.arrow, color="black", line_width=2.5)
        # (source, x, y, marker, size, fill, line); a triangle points along "angle"
        markers = (
            (self.start, "x", "y", "circle", 16, "#F0E442", "black"),
            (self.handle, "x", "y", "triangle", 16, "#F0E442", "black"),
            (self.cursor, "x", "y", "triangle", 14, "#0072B2", "white"),
            (self.cursor, "x_r", "y_r", "circle", 9, "#888888", "white"),
        )
        start_r, handle_r, cursor_r, cursor_ref_r = (
            plane.scatter(
                x, y, source=src, marker=marker, size=size, fill_color=fill, line_color=line,
                **({"angle": "angle"} if marker == "triangle" else {}),
            )
            for src, x, y, marker, size, fill, line in markers
        )  # fmt: skip
        tool = PointDrawTool(renderers=[start_r, handle_r], add=False, drag=True)
        plane.add_tools(tool)
        plane.toolbar.active_drag = tool
        legend = Legend(
            items=[
                ("ring", [ring_r]),
                ("VdP reference", [ref_r]),
                ("robot (this scenario)", [robot_r]),
                *[(label, [r]) for (_, label), r in zip(BASELINES, base_r, strict=True)],
                ("start pose and heading", [start_r, handle_r]),
                ("robot / reference at t", [cursor_r, cursor_ref_r]),
                ("entry map", [entry_r]),
            ],
            orientation="horizontal",
            click_policy="hide",
            nrows=3,
        )
        plane.add_layout(legend, "below")
        self.start.on_change("data", self._on_drag)
        self.handle.on_change("data", self._on_drag)
        return plane

    def _time_plots(self) -> tuple[Any, Any, Any]:
        """The tracking errors, the inputs and the Lyapunov function against time."""
        err = self._time_plot("Tracking errors", "e1, e2 [m]", None)
        for name, colour in zip(("e1", "e2"), ("#0072B2", "#D55E00"), strict=True):
            err.line(f"t_{name}", name, source=self.series, color=colour, legend_label=name)
        # One unit per axis: the heading error on its own axis, on the right.
        e3 = err.line(
            "t_e3", "e3", source=self.series, color="#009E73", legend_label="e3 (right axis)",
            y_range_name="rad",
        )  # fmt: skip
        twin_axis(err, "rad", "e3 [rad]", e3)
        inputs = self._time_plot("Inputs", "v [m/s]", err)
        inputs.line("t_v", "v", source=self.series, color="#0072B2", alpha=0.6, legend_label="v")
        omega = inputs.line(
            "t_omega", "omega", source=self.series, color="#D55E00",
            legend_label="omega (right axis)", y_range_name="rad",
        )  # fmt: skip
        twin_axis(inputs, "rad", "omega [rad/s]", omega)
        lyap = self._time_plot("Lyapunov function", "V [m²]", err)
        lyap.line("t_V", "V", source=self.series, color="#000000", legend_label="V")
        for p in (err, inputs, lyap):
            p.legend.click_policy = "hide"
            p.legend.orientation = "horizontal"
            p.add_layout(p.legend[0], "above")  # above the plot: it hides no data
        return err, inputs, lyap

    def _timeline(self) -> Any:
        """The time slider (``self.slider``) that moves the cursors; returns the play button."""
        t_end = float(self.view.series["t"][-1])
        self.slider = Slider(
            start=0.0,
            end=t_end,
            value=0.0,
            step=t_end / 1000,
            title="time t (s)",
            width=420,
            name="time",
            css_classes=["rn-time"],
        )
        cursor_js = CustomJS(
            args={
                "traj": self.traj,
                "slider": self.slider,
                "cursor": self.cursor,
                "tcursor": self.tcursor,
            },
            code=_CURSOR_JS,
        )
        self.slider.js_on_change("value", cursor_js)
        self.traj.js_on_change("data", cursor_js)
        self.traj.js_on_change("data", CustomJS(code=_DRAWN_JS))
        play = Button(label="▶ play", width=100, css_classes=["rn-play"])
        play.js_on_click(CustomJS(args={"slider": self.slider, "button": play}, code=_PLAY_JS))
        return play

    def _controls(self) -> Any:
        """The scenario keys' widgets in their groups, in two columns."""
        self.inputs: dict[str, TextInput | Select] = {}
        self.errors: dict[str, Div] = {}
        labels = dict(CONTROLS)
        groups: list[list[Any]] = []
        for title, keys in CONTROL_GROUPS:
            widgets: list[Any] = [Div(text=f"<b>{title}</b>", width=WIDGET_WIDTH)]
            for key in keys:
                widgets += self._control(key, labels[key])
            groups.append(widgets)
        half = (len(groups) + 1) // 2
        note = Div(
            text="Values are read as <code>ringnav run --set KEY=VALUE</code> reads them "
            "(<code>pi/4</code> works); press Enter to apply.",
            width=2 * WIDGET_WIDTH + 20,
        )
        return column(
            note,
            row(
                column(*[w for g in groups[:half] for w in g]),
                column(*[w for g in groups[half:] for w in g]),
            ),
        )

    def _side(self) -> Any:
        """The metrics table, the run's status, the overlays' choices and the export button."""
        # What a user typed reaches the page in these Divs: as text, never as HTML.
        self.status = Div(text="", width=340, css_classes=["rn-status"], render_as_text=True)
        self.table = Div(text="", width=340, css_classes=["rn-metrics"])
        self.baselines = CheckboxGroup(
            labels=[f"{label}" for _, label in BASELINES], active=[], css_classes=["rn-baselines"]
        )
        self.baselines.on_change("active", self._on_overlay_choice)
        self.entry_on = CheckboxGroup(
            labels=["entry map layer (batch engine)"], active=[], css_classes=["rn-entry"]
        )
        self.entry_metric = Select(
            title="entry map metric",
            value=ENTRY_METRICS[0][0],
            options=[(k, label) for k, label in ENTRY_METRICS],
            width=200,
        )
        self.entry_on.on_change("active", self._on_overlay_choice)
        self.entry_metric.on_change("value", self._on_overlay_choice)
        self.overlay_status = Div(
            text="", width=340, css_classes=["rn-overlay-status"], render_as_text=True
        )
        export = Button(
            label="⬇ export scenario TOML",
            button_type="primary",
            width=220,
            css_classes=["rn-export"],
        )
        export.js_on_click(CustomJS(args={"exported": self.exported}, code=_EXPORT_JS))
        return column(
            Div(text="<b>Metrics</b> (from <code>ringnav run</code>'s library call)"),
            self.table,
            self.status,
            Div(text="<b>Baselines</b> from the same start (the entry benchmark's set-up)"),
            self.baselines,
            self.entry_on,
            self.entry_metric,
            self.overlay_status,
            export,
        )

    def _control(self, key: str, label: str) -> list[Any]:
        """The widget of scenario key ``key`` and the line under it for its error."""
        spec = key_for(key)
        value = self.explorer.texts.get(key, "")
        widget: TextInput | Select
        if spec.kind == "choice":
            widget = Select(title=label, value=value, options=list(spec.choices))
        else:
            widget = TextInput(title=label, value=value)
        widget.update(width=WIDGET_WIDTH, css_classes=[css_name(key)])
        widget.on_change("value", partial(self._on_text, key))
        error = Div(
            text="",
            width=WIDGET_WIDTH,
            css_classes=[css_name(key) + "-error", "rn-error"],
            styles={"color": "#B00020", "font-size": "12px"},
            render_as_text=True,  # the message quotes the value typed
        )
        self.inputs[key], self.errors[key] = widget, error
        return [widget, error]

    def _time_plot(self, title: str, y_label: str, share: Any) -> Any:
        shared = {"x_range": share.x_range} if share is not None else {}
        p = figure(
            title=title,
            x_axis_label="t [s]",
            y_axis_label=y_label,
            frame_width=330,
            frame_height=190,
            tools="xpan,xwheel_zoom,reset,save",
            **shared,
        )
        # The time slider's cursor, a glyph (an annotation span leaves the legend undrawn).
        p.vspan(x="t", source=self.tcursor, line_color="#999999", line_dash="dotted")
        return p

    # -- data ---------------------------------------------------------------------------
    def _pose(self) -> tuple[float, float, float]:
        sc = self.scenario
        return float(sc["robot.x0"]), float(sc["robot.y0"]), float(sc["robot.theta0"])

    def _show(self, view: RunView) -> None:
        """Draw the run ``view`` of ``self.scenario``."""
        self.view = view
        cx, cy, rho = view.ring
        phi = np.linspace(0.0, 2.0 * np.pi, 361)
        self.ring_src.data = {"x": cx + rho * np.cos(phi), "y": cy + rho * np.sin(phi)}
        self._place_start(*self._pose())
        t_end = float(view.series["t"][-1])
        self.slider.update(
            end=t_end, step=max(t_end / 1000, 1e-6), value=min(self.slider.value, t_end)
        )
        self.series.data = time_samples(view.series)
        self.traj.data = path_samples(view.series)
        s = view.series
        i = min(int(np.searchsorted(s["t"], self.slider.value)), len(s["t"]) - 1)
        self.cursor.data = {
            "x": [s["x"][i]],
            "y": [s["y"][i]],
            "x_r": [s["x_r"][i]],
            "y_r": [s["y_r"][i]],
            "angle": [s["theta"][i] - math.pi / 2],
        }
        self.tcursor.data = {"t": [float(s["t"][i])]}
        m = view.metrics
        rows = [(k, label, m.get(k)) for k, label in SHOWN_METRICS]
        self.metrics.data = {
            "metric": [k for k, _, _ in rows],
            "label": [label for _, label, _ in rows],
            "value": [v if isinstance(v, float | int | str) else None for _, _, v in rows],
            "shown": [_shown(v) for _, _, v in rows],
        }
        cells = "".join(
            f"<tr><td style='padding:2px 12px 2px 0'>{html.escape(label)}</td>"
            f"<td style='text-align:right'>{html.escape(_shown(v))}</td></tr>"
            for _, label, v in rows
        )
        self.table.text = f"<table style='font-size:13px'>{cells}</table>"
        sc = self.scenario
        self.exported.data = {"text": [export_toml(sc)], "name": [f"{sc.name}-explored.toml"]}
        span = 3.3 * rho
        if not (self.plane.x_range.start <= cx - rho and cx + rho <= self.plane.x_range.end):
            self.plane.x_range.update(start=cx - span, end=cx + span)
            self.plane.y_range.update(start=cy - span, end=cy + span)

    def _place_start(self, x: float, y: float, theta: float) -> None:
        length = HANDLE * self.view.ring[2]
        hx, hy = x + length * math.cos(theta), y + length * math.sin(theta)
        # The handles placed lately: the browser may still send one back (not a turn).
        self._placed = [*self._placed[-3:], (hx, hy)]
        self._syncing = True
        try:
            self.start.data = {"x": [x], "y": [y]}
            self.handle.data = {"x": [hx], "y": [hy], "angle": [theta - math.pi / 2]}
            self.arrow.data = {"x": [x, hx], "y": [y, hy]}
        finally:
            self._syncing = False

    # -- callbacks ----------------------------------------------------------------------
    def _on_text(self, key: str, _attr: str, _old: Any, new: Any) -> None:
        if self._syncing:
            return
        self._apply(self.explorer.with_text(key, str(new)), changed=key)

    def _on_drag(self, _attr: str, _old: Any, _new: Any) -> None:
        if self._syncing:
            return
        x0, y0, theta0 = self._pose()
        sx, sy = list(self.start.data["x"]), list(self.start.data["y"])
        hx, hy = list(self.handle.data["x"]), list(self.handle.data["y"])
        if len(sx) != 1 or len(hx) != 1:  # a point deleted (Backspace): put it back
            self._place_start(x0, y0, theta0)
            return
        x, y = float(sx[0]), float(sy[0])
        handle = (float(hx[0]), float(hy[0]))
        if (x, y) != (x0, y0):  # the start moved: keep the heading
            theta = theta0
        elif all(math.dist(handle, h) > 1e-9 * self.view.ring[2] for h in self._placed):
            theta = math.atan2(handle[1] - y, handle[0] - x)  # the handle moved: turn
        else:
            return  # the browser echoing a handle that the server placed
        explorer = self.explorer.start_moved(x, y, theta)
        self._syncing = True
        try:
            for key, value in (("robot.x0", x), ("robot.y0", y), ("robot.theta0", theta)):
                self.inputs[key].value = repr(value)
        finally:
            self._syncing = False
        if not self._apply(explorer, changed="robot.x0"):
            self._place_start(x0, y0, theta0)

    def _apply(self, explorer: Explorer, changed: str) -> bool:
        """Validate and run ``explorer``'s scenario; on an error keep the last valid run."""
        self.explorer = explorer
        t0 = time.perf_counter()
        try:
            sc = explorer.scenario()
            view = run_view(sc)
        except ConfigError as exc:
            self._show_error(exc, changed)
            return False
        compute = time.perf_counter() - t0
        for div in self.errors.values():
            div.text = ""
        self.scenario = sc
        self._show(view)
        note = "" if view.status == "ok" else f": {view.message}"
        self.status.styles = {}
        self.status.text = (
            f"run {view.status}{note}; computed in {1e3 * compute:.0f} ms "
            f"({len(view.series['t'])} samples)"
        )
        self._request_overlays()
        return True

    def _show_error(self, exc: ConfigError, changed: str) -> None:
        """The CLI's line under the control it names, and under the one just changed."""
        message = f"ringnav: error: {exc}"
        for div in self.errors.values():
            div.text = ""
        for key in {exc.field, changed}:
            if key in self.errors:
                self.errors[key].text = message
        self.status.styles = {"color": "#B00020"}
        self.status.text = f"{message} (showing the last valid run)"

    # -- overlays (worker thread) ------------------------------------------------------
    def _on_overlay_choice(self, _attr: str, _old: Any, _new: Any) -> None:
        self._request_overlays()

    def _request_overlays(self) -> None:
        self.generation += 1
        gen, sc = self.generation, self.scenario
        names = tuple(BASELINES[i][0] for i in sorted(self.baselines.active))
        for name, src in self.base_src.items():
            if name not in names:
                src.data = {"x": [], "y": []}
        want_entry = bool(self.entry_on.active)
        metric = self.entry_metric.value
        if not want_entry:
            self.entry.data = {"image": [], "x": [], "y": [], "dw": [], "dh": []}
            self.colour_bar.visible = False
        if not names and not want_entry:
            self.overlay_status.text = ""
            return
        self.overlay_status.text = "computing overlays…" + (
            " (the first entry map compiles the batch kernel, up to a minute once)"
            if want_entry
            else ""
        )
        self.executor.submit(self._overlays, gen, sc, names, metric if want_entry else None)

    def _overlays(self, gen: int, sc: Scenario, names: tuple[str, ...], metric: str | None) -> None:
        if gen != self.generation:
            return  # a newer change was made while this one waited: skip its work
        t0 = time.perf_counter()
        try:
            paths = baseline_runs(sc, names) if names else {}
            layer = entry_layer(sc, metric) if metric else None
            done: Callable[[], None] = partial(
                self._show_overlays, gen, paths, layer, time.perf_counter() - t0
            )
        except ConfigError as exc:
            done = partial(self._overlay_error, gen, exc)
        self.doc.add_next_tick_callback(done)

    def _overlay_error(self, gen: int, exc: ConfigError) -> None:
        if gen == self.generation:
            self.overlay_status.text = f"overlay: ringnav: error: {exc}"

    def _show_overlays(
        self,
        gen: int,
        paths: dict[str, dict[str, np.ndarray]],
        layer: EntryLayer | None,
        seconds: float,
    ) -> None:
        if gen != self.generation:
            return  # a newer change is on its way
        for name, path in paths.items():
            self.base_src[name].data = {"x": path["x"], "y": path["y"]}
        if layer is not None:
            dx = float(layer.x[1] - layer.x[0])
            label = dict(ENTRY_METRICS)[layer.metric]
            self.entry.data = {
                "image": [layer.values],
                "x": [float(layer.x[0]) - dx / 2],
                "y": [float(layer.y[0]) - dx / 2],
                "dw": [float(layer.x[-1] - layer.x[0]) + dx],
                "dh": [float(layer.y[-1] - layer.y[0]) + dx],
            }
            finite = layer.values[np.isfinite(layer.values)]
            mapper = self.mappers[layer.metric]
            if finite.size:
                mapper.update(low=float(finite.min()), high=float(finite.max()))
            self.entry_r.glyph.color_mapper = mapper
            self.colour_bar.update(
                visible=True,
                color_mapper=mapper,
                title=f"entry map: {label}, every start heading {layer.heading:.2f} rad",
            )
        note = (
            f"; entry map of {layer.values.size} starts (blank: never reaches the ring)"
            if layer is not None
            else ""
        )
        self.overlay_status.text = f"overlays computed in {seconds:.1f} s{note}"


def _shown(value: Any) -> str:
    if isinstance(value, float):
        return "not reached" if math.isnan(value) else f"{value:.4g}"
    return "" if value is None else str(value)


def twin_axis(p: Any, name: str, label: str, renderer: Any) -> None:
    """A second y axis on the right of ``p``, ranged on ``renderer`` alone (one unit per axis)."""
    p.extra_y_ranges = {name: DataRange1d(renderers=[renderer])}
    p.y_range.renderers = [r for r in p.renderers if r is not renderer and hasattr(r, "glyph")]
    p.add_layout(LinearAxis(y_range_name=name, axis_label=label), "right")
