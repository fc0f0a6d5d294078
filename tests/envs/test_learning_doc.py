"""docs/LEARNING.md's observation table is the environments' own (ringnav.envs.kernel)."""

from __future__ import annotations

import re
from pathlib import Path

from ringnav.envs.kernel import OBSERVATION

DOC = Path(__file__).resolve().parents[2] / "docs" / "LEARNING.md"


def observation_table() -> str:
    """The table of :data:`OBSERVATION` as docs/LEARNING.md shows it."""
    rows = ["| # | name | unit | meaning |", "|---|---|---|---|"]
    rows += [f"| {i} | `{n}` | {u} | {m} |" for i, (n, u, m) in enumerate(OBSERVATION)]
    return "\n".join(rows)


def test_the_docs_observation_table_is_the_kernels() -> None:
    text = DOC.read_text()
    block = re.search(
        r"<!-- observation table:.*?-->\n(.*?)\n<!-- end observation table -->", text, re.S
    )
    assert block is not None, "docs/LEARNING.md lost its observation table markers"
    assert block.group(1) == observation_table()
