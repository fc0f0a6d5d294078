"""``ringnav reproduce``: run every paper scenario and write a side-by-side report."""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from ringnav.core.errors import MissingExtraError
from ringnav.core.jsonio import dumps
from ringnav.core.progress import Progress
from ringnav.core.provenance import markdown, provenance_of_many
from ringnav.core.tables import cell
from ringnav.core.units import units_of
from ringnav.drivers.runner import RunResult, check_budget, run, write_outputs
from ringnav.io.outdir import atomic_path, write_text_atomic
from ringnav.metrics import METRIC_KEYS
from ringnav.references.vdp import VanDerPol
from ringnav.reports.errata import errata_checks
from ringnav.scenarios.build import build_reference
from ringnav.scenarios.config import VdpReference
from ringnav.scenarios.engines import check_engine
from ringnav.scenarios.loader import Scenario, bundled_names, load_scenario
from ringnav.studies.circle_phase import PhaseScan, scan_circle_phase
from ringnav.studies.tables import write_csv

Log = Callable[[str], None]

#: Metrics shown for every closed-loop scenario in the report: the metrics of
#: ``metrics.json`` but the heading's integral, the final errors and the status.
REPORT_METRICS = tuple(
    k for k in METRIC_KEYS if k not in {"iae_e3_5s", "status"} and not k.startswith("final_abs")
)


def paper_scenarios() -> list[str]:
    """Bundled scenarios that reproduce a figure of the paper (``scenario.figure`` set),
    in the paper's order (by figure number, then name)."""
    keyed = []
    for name in bundled_names():
        figure = load_scenario(name).config.scenario.figure
        if figure:
            number = re.search(r"\d+", figure)
            keyed.append((int(number.group()) if number else 999, name))
    return [name for _, name in sorted(keyed)]


@dataclass(frozen=True, slots=True)
class Skipped:
    """A paper scenario left out because an optional extra it needs is not installed."""

    name: str
    figure: str
    reason: str  # the one-line MissingExtraError, with the pip command that installs the extra


def skipped_scenarios(scenarios: Mapping[str, Scenario]) -> list[Skipped]:
    """The scenarios whose engine needs a missing extra (``exp6``/``exp7`` without MuJoCo)."""
    skipped = []
    for name, sc in scenarios.items():
        try:
            check_engine(sc)
        except MissingExtraError as exc:
            skipped.append(Skipped(name, sc.config.scenario.figure, str(exc)))
    return skipped


def skipped_lines(skipped: Sequence[Skipped]) -> list[str]:
    """One line per missing extra: the scenarios it leaves out and how to install it."""
    by_reason: dict[str, list[str]] = {}
    for s in skipped:
        by_reason.setdefault(s.reason, []).append(s.name)
    return [f"{', '.join(names)}: {reason}" for reason, names in by_reason.items()]


def reproduce(
    out: Path, *, overrides: Sequence[str] = (), log: Log = print, progress: Progress | None = None
) -> dict[str, RunResult]:
    """Run the paper scenarios into ``out/<name>/`` and write ``out/report.md``.

    ``overrides`` are ``--set KEY=VALUE`` strings applied to every scenario (a
    quick smoke run: ``sim.t_final=2``); the report then says so. A scenario
    whose engine needs an optional extra that is not installed (the Section 6
    MuJoCo replica without ``ringnav[physics]``) is skipped, and both the log
    and the report say which and how to install it. ``progress(done, total)``
    counts the scenarios run (:mod:`ringnav.core.progress`).
    """
    scenarios = {name: load_scenario(name, overrides) for name in paper_scenarios()}
    for sc in scenarios.values():  # refuse an oversized run before the first one starts
        check_budget(sc)
    skipped = skipped_scenarios(scenarios)
    for line in skipped_lines(skipped):
        log(f"skipping {line}")
    names = [n for n in scenarios if n not in {s.name for s in skipped}]
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, RunResult] = {}
    if progress is not None:
        progress(0, len(names))
    for i, name in enumerate(names, 1):
        t0 = time.perf_counter()
        sc = scenarios[name]
        result = run(sc)
        write_outputs(result, out / name)
        results[name] = result
        took = time.perf_counter() - t0
        log(f"[{i}/{len(names)}] {name}: {result.trajectory.status} in {took:.1f} s")
        if progress is not None:
            progress(i, len(names))

    scan = None
    if "fig4" in results:
        t0 = time.perf_counter()
        fig4 = load_scenario("fig4", overrides)
        scan = scan_circle_phase(fig4, t_final=min(10.0, fig4.config.sim.t_final))
        _write_scan(scan, out / "fig4-scan")
        log(f"[scan] fig4 circle phase scan in {time.perf_counter() - t0:.1f} s")
    if {"fig2", "fig4", "fig4-fair"} <= results.keys():
        from ringnav.viz.compare import save_comparison

        save_comparison(
            [results["fig2"], results["fig4"], results["fig4-fair"]],
            ["VdP (fig2)", "circle, paper (fig4)", "circle, fair (fig4-fair)"],
            out / "comparison.png",
            title="Figs. 2 and 4: VdP reference against the circle baselines (simulation)",
        )
    from ringnav.reports.section6 import save_fig8

    save_fig8(results, out)
    report = render_report(results, scan, overrides, skipped=skipped)
    write_text_atomic(out / "report.md", report)
    summary: dict[str, object] = {n: r.metrics for n, r in results.items()}
    summary["units"] = units_of(dict.fromkeys(k for r in results.values() for k in r.metrics))
    summary["provenance"] = provenance_of_many({n: r.scenario.values for n, r in results.items()})
    write_text_atomic(out / "summary.json", dumps(summary))
    log(f"report: {out / 'report.md'}")
    for line in skipped_lines(skipped):
        log(f"not reproduced: {line}")
    return results


def _write_scan(scan: PhaseScan, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    directions = ("cw", "ccw")
    table = {
        "phase": [float(p) for _ in directions for p in scan.phase],
        "direction": [d for d in directions for _ in scan.phase],
        "peak_abs_v": [float(v) for d in directions for v in scan.peak_abs_v[d]],
        "peak_abs_omega": [float(w) for d in directions for w in scan.peak_abs_omega[d]],
    }
    write_csv(out / "phase_scan.csv", table)  # and phase_scan.units.json
    from ringnav.viz.compare import save_phase_scan

    with atomic_path(out / "phase_scan.png") as tmp:
        save_phase_scan(scan, tmp)


def render_report(
    results: dict[str, RunResult],
    scan: PhaseScan | None,
    overrides: Sequence[str] = (),
    *,
    skipped: Sequence[Skipped] = (),
) -> str:
    """The markdown report: paper numbers beside ours, per scenario, and the errata checks.

    ``skipped`` scenarios (an optional extra missing) are listed at the top.
    """
    lines = [
        "# ringnav reproduction report",
        "",
        "Produced by `ringnav reproduce`. Every number below was measured by this run;",
        "'paper' columns quote the paper where it states a number.",
        "",
    ]
    if overrides:
        shown = " ".join(f"--set {o}" for o in overrides)
        lines += [f"**Modified run**: every scenario was run with `{shown}`.", ""]
    if skipped:
        figures = ", ".join(dict.fromkeys(s.figure for s in skipped if s.figure))
        lines += [
            f"**Incomplete run**: {len(skipped)} paper scenario(s) ({figures}) were not run,",
            "because an optional extra they need is not installed:",
            "",
            *(f"- {line}" for line in skipped_lines(skipped)),
            "",
            "Install the extra and rerun `ringnav reproduce` to add them.",
            "",
        ]
    for name, res in results.items():
        lines += _scenario_section(name, res, overrides)
    if scan is not None:
        lines += _scan_section(scan)
    from ringnav.reports.section6 import item8_section

    lines += item8_section(results)
    ref_sc = results.get("fig2") or results.get("fig1")
    if ref_sc is not None:
        ref = build_reference(ref_sc.scenario)
        if isinstance(ref, VanDerPol):
            lines += _errata_section(ref, ref_sc)
    lines += markdown(provenance_of_many({n: r.scenario.values for n, r in results.items()}))
    return "\n".join(lines) + "\n"


def _scenario_section(name: str, res: RunResult, overrides: Sequence[str]) -> list[str]:
    """A scenario's section: its command and the paper's numbers beside this run's."""
    sc = res.scenario
    meta = sc.config.scenario
    lines = [f"## {meta.figure or name} -- `{name}`", ""]
    if meta.description:
        lines += [meta.description, ""]
    sets = "".join(f" --set {o}" for o in overrides)
    lines += [f"Command: `ringnav run {name}{sets} --out DIR`", ""]
    paper = sc.paper
    keys = list(res.metrics) if meta.kind == "portrait" else list(REPORT_METRICS)
    if sc.config.plant.kind != "ideal":
        from ringnav.reports.section6 import RUNTIME_REPORT_METRICS

        keys += [k for k in RUNTIME_REPORT_METRICS if k not in keys]
    keys += [k for k in paper if k not in keys]
    lines += ["| metric | paper | ours |", "|---|---|---|"]
    lines += [
        f"| {k} | {cell(paper.get(k))} | {cell(res.metrics.get(k))} |"
        for k in keys
        if k != "status"
    ]
    if meta.paper_source:
        lines += ["", f"Paper source: {meta.paper_source}."]
    lines.append("")
    return lines


def _scan_section(scan: PhaseScan) -> list[str]:
    lines = ["## Circle baseline: start phase and direction (NOTES item 7)", ""]
    lines += [
        "| direction | min peak omega | max peak omega | at nearest phase |",
        "|---|---|---|---|",
    ]
    import numpy as np

    i_near = int(np.argmin(np.abs(np.angle(np.exp(1j * (scan.phase - scan.nearest_phase))))))
    for d in ("cw", "ccw"):
        w = scan.peak_abs_omega[d]
        lines.append(f"| {d} | {w.min():.3g} | {w.max():.3g} | {w[i_near]:.3g} |")
    lines += ["", "Figure: `fig4-scan/phase_scan.png`; data: `fig4-scan/phase_scan.csv`.", ""]
    return lines


def _errata_section(ref: VanDerPol, res: RunResult) -> list[str]:
    start = res.scenario.config.reference.select()
    assert isinstance(start, VdpReference)
    chk = errata_checks(ref, start.x0, start.y0)
    return [
        "## Errata checks (NOTES.md)",
        "",
        "| item | claim | measured |",
        "|---|---|---|",
        f"| 2 | theta_r(0) from the tangent, not pi/4 = {chk['theta_r0_paper']:.4f} | "
        f"{chk['theta_r0_tangent']:.4f} rad |",
        f"| 3 | (14)-(15) circulate clockwise: polar rate on the cycle is -mu | "
        f"{chk['polar_rate_on_cycle']:.4g} rad/s |",
        f"| 4 | the paper's reversal -f makes the cycle repelling: escape to 1000 m | "
        f"after {cell(chk['reversed_escape_time'])} s |",
        f"| 6 | reference speed off the cycle, at (0, 3 rho) | {chk['speed_at_3rho']:.4g} m/s |",
        "",
    ]
