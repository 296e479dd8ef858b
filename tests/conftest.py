"""Test session set-up: offscreen MuJoCo rendering when there is no display."""

import os

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")  # read by mujoco at import, so set it first
