"""A recording opened in Rerun's web viewer, in headless Chromium, shows the blueprint.

Needs Debian's ``chromium`` (``.ci/run`` installs it) and playwright. Slow: the
viewer takes 30 s to several minutes to load on a 2-core machine without a GPU.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from hrpstop.viz.screenshot import CHROMIUM, blueprint_shown, image_stats

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    from conftest import stop_row

    path = tmp_path_factory.mktemp("viewer") / "stop.rrd"
    out = stop_row(0.3, step=2, method="map3d", n_steps=4, rrd=str(path))
    assert not out["fell"]
    return path


def test_flat_pages_are_not_the_blueprint():
    """The loading screen and a page of one colour fail the check (it can fail)."""
    dark = np.full((720, 1280, 3), 14, np.uint8)
    assert not blueprint_shown(image_stats(dark))
    spinner = np.full((720, 1280, 3), 255, np.uint8)
    spinner[340:360, 620:660] = 0
    assert not blueprint_shown(image_stats(spinner))


@pytest.mark.skipif(
    not os.path.exists(CHROMIUM) and not os.environ.get("CI"),
    reason="Debian's chromium is not installed (apt-get install chromium); CI must have it",
)
def test_screenshot_shows_the_blueprint_not_the_loading_screen(recording, tmp_path):
    pytest.importorskip("playwright")
    from PIL import Image

    from hrpstop.cli import main
    from hrpstop.viz.screenshot import screenshot_recording

    png, loading = tmp_path / "viewer.png", tmp_path / "loading.png"
    stats = screenshot_recording(recording, png, wait=480.0, loading_png=loading)
    assert blueprint_shown(stats)
    assert stats.measured_pixels > 0.004 and stats.reference_pixels > 0.004
    first = image_stats(np.asarray(Image.open(loading).convert("RGB")))
    assert not blueprint_shown(first)  # 1 s after opening: still the loading screen
    assert main(["replay", str(recording) + ".missing", "--screenshot", str(png)]) == 2
