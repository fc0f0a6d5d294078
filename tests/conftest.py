"""Shared test set-up: headless plotting and small scenario helpers."""

from __future__ import annotations

import os
import sys

os.environ.setdefault("MPLBACKEND", "Agg")
# MuJoCo picks its OpenGL backend when first imported: headless EGL on Linux, so the
# renderer tests run (they skip cleanly where no context can be made).
if sys.platform.startswith("linux"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import matplotlib

matplotlib.use("Agg")
