"""Sweep specs shared by the sweep tests: a spec on a base file of its own."""

BASE = """
[scenario]
base = "fig2"

[sim]
t_final = 0.5
"""

SPEC = """
[sweep]
base = "base.toml"
seed = 5
chunk_size = 3

[grid]
"robot.x0" = {start = -2, stop = 2, num = 4}
"controller.sign" = {values = ["explicit", "implicit"]}
"""
