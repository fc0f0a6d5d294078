"""Section 6 of the paper in ``ringnav reproduce``: the Fig. 8 comparison and NOTES item 8.

Called by :func:`ringnav.reports.reproduce.reproduce` once the bundled scenarios have
run; it writes the Fig. 8 style comparison of the VdP (``exp6``) and circle
(``exp7``) replicas and returns the report section that settles NOTES item 8
(printed ``mu = 1`` against ``mu = 0.45`` matching the reported speeds).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from ringnav.core.tables import cell

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.drivers.runner import RunResult

#: (VdP scenario, circle scenario, file, caption) of each Fig. 8 comparison.
PAIRS = (
    ("exp6", "exp7", "fig8-comparison.png", "printed mu = 1"),
    ("exp6-matched", "exp7-matched", "fig8-comparison-matched.png", "mu = 0.45"),
)

#: Metrics of the item-8 table.
ITEM8_METRICS = (
    "peak_abs_v",
    "peak_abs_omega",
    "peak_abs_e1",
    "peak_abs_e2",
    "peak_pos_error_5s",
    "peak_abs_e3_5s",
    "peak_pos_error_5s_hat",
    "final_radius_error",
    "est_pos_error_max",
)

#: Extra metrics shown in the report for every runtime (robot replica) run.
RUNTIME_REPORT_METRICS = (
    "peak_pos_error_5s",
    "peak_abs_e3_5s",
    "peak_pos_error_5s_hat",
    "est_pos_error_max",
    "est_pos_error_final",
    "est_theta_error_max",
    "watchdog_stops",
)


def save_fig8(results: Mapping[str, RunResult], out: Path) -> list[Path]:
    """Write each Fig. 8 comparison whose two runs are present; return the paths."""
    from ringnav.viz.compare import save_comparison

    paths = []
    for vdp, circle, name, caption in PAIRS:
        if vdp in results and circle in results:
            save_comparison(
                [results[vdp], results[circle]],
                [f"VdP reference ({vdp})", f"circle reference ({circle})"],
                out / name,
                title=f"Fig. 8: VdP reference against the circle, MuJoCo replica ({caption})",
            )
            paths.append(out / name)
    return paths


def item8_section(results: Mapping[str, RunResult]) -> list[str]:
    """Markdown lines: the paper's Section 6 numbers beside the printed and matched runs."""
    groups = [
        (paper_of, [n for n in names if n in results])
        for paper_of, names in (
            ("exp6", ("exp6", "exp6-matched")),
            ("exp7", ("exp7", "exp7-matched")),
        )
    ]
    groups = [(p, names) for p, names in groups if p in results]
    if not groups:
        return []
    head = "| metric |"
    rule = "|---|"
    for p, names in groups:
        head += f" paper (Fig. {p[-1]}) |" + "".join(f" {n} |" for n in names)
        rule += "---|" * (1 + len(names))
    lines = [
        "## Section 6 replica: printed mu against matched mu (NOTES item 8)",
        "",
        "MuJoCo replica with sensors, odometry + gyro estimator and the 50 Hz runtime.",
        "Errors are true (against MuJoCo's ground truth) unless marked `_hat` (as the",
        "robot's estimate saw them, which is what an experiment can report).",
        "",
        head,
        rule,
    ]
    for k in ITEM8_METRICS:
        row = f"| {k} |"
        for p, names in groups:
            row += f" {cell(results[p].scenario.paper.get(k), 3)} |"
            row += "".join(f" {cell(results[n].metrics.get(k), 3)} |" for n in names)
        lines.append(row)
    lines += [
        "",
        "Figures: `fig8-comparison.png` (printed mu), `fig8-comparison-matched.png` (mu = 0.45).",
        "",
    ]
    return lines
