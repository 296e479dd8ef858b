"""A screenshot of a recording as a person sees it: Rerun's web viewer in headless Chromium.

:func:`screenshot_recording` serves an ``.rrd`` file with ``rerun PATH
--web-viewer --renderer webgl`` (the viewer's own web server and gRPC proxy,
on free ports), opens it in headless Chromium driven by playwright, waits for
the viewer to load the recording and draw the blueprint, and saves a PNG.

Chromium is the Debian package ``chromium`` (``/usr/bin/chromium``); without
a GPU it renders WebGL through ANGLE's SwiftShader backend
(``--use-gl=angle --use-angle=swiftshader --enable-unsafe-swiftshader``). On a
2-core machine without a GPU the viewer takes 30-60 s to load.

:func:`blueprint_shown` tells a loaded viewer from its loading screen by
pixel statistics (see its docstring); the screenshot is only written over
``png`` when it passes, so a loading screen never replaces a good picture.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hrpstop.atomic import atomic_path
from hrpstop.errors import ConfigError, SimulationError

__all__ = [
    "CHROMIUM",
    "CHROMIUM_ARGS",
    "ScreenshotStats",
    "blueprint_shown",
    "image_stats",
    "screenshot_recording",
]

CHROMIUM = "/usr/bin/chromium"
"""Debian's Chromium (``apt-get install chromium``)."""
CHROMIUM_ARGS = ("--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader")
"""WebGL without a GPU: ANGLE on SwiftShader."""


@dataclass(frozen=True)
class ScreenshotStats:
    """Pixel statistics of a viewer screenshot.

    Attributes:
        width: image width [px].
        height: image height [px].
        distinct_colors: number of distinct RGB colours (quantised to 4 bits per channel).
        busy_columns: fraction of 16 px-wide vertical bands, in the image's
            middle 80 % height, whose standard deviation exceeds 8 grey levels.
        busy_rows: the same for 16 px-high horizontal bands.
    """

    width: int
    height: int
    distinct_colors: int
    busy_columns: float
    busy_rows: float

    def to_dict(self) -> dict[str, float]:
        """Plain values."""
        return {
            "width": self.width,
            "height": self.height,
            "distinct_colors": self.distinct_colors,
            "busy_columns": self.busy_columns,
            "busy_rows": self.busy_rows,
        }


def image_stats(rgb: np.ndarray) -> ScreenshotStats:
    """Pixel statistics of an RGB(A) image, shape (H, W, 3 or 4), uint8."""
    rgb = np.asarray(rgb)[..., :3]
    if rgb.ndim != 3 or rgb.shape[0] < 32 or rgb.shape[1] < 32:
        raise ConfigError(f"need an (H >= 32, W >= 32, 3) image; got shape {rgb.shape}")
    h, w = rgb.shape[:2]
    quantised = (rgb.astype(np.uint16) >> 4).reshape(-1, 3)
    keys = (quantised[:, 0] << 8) | (quantised[:, 1] << 4) | quantised[:, 2]
    grey = rgb.astype(float).mean(axis=2)[int(0.1 * h) : int(0.9 * h)]
    band = 16
    cols = [grey[:, x : x + band].std() > 8 for x in range(0, w - band + 1, band)]
    rows = [grey[y : y + band].std() > 8 for y in range(0, grey.shape[0] - band + 1, band)]
    return ScreenshotStats(
        width=w,
        height=h,
        distinct_colors=int(np.unique(keys).size),
        busy_columns=float(np.mean(cols)),
        busy_rows=float(np.mean(rows)),
    )


def blueprint_shown(stats: ScreenshotStats) -> bool:
    """Whether a screenshot shows the blueprint's views rather than the loading screen.

    The loading screen is a flat dark page with a small logo and a spinner in
    its centre: few colours, and only the central bands are busy. The
    blueprint's 3-D view (grid, robot, polygon), time-series plots (lines,
    axes, labels) and text log fill the width and the height with detail.
    The thresholds (at least 60 % of the bands busy both ways, at least 40
    colours) were read off screenshots of both (see ``tests/test_viewer.py``).
    """
    return stats.busy_columns >= 0.6 and stats.busy_rows >= 0.6 and stats.distinct_colors >= 40


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Two captures that differ by less than one grey level on average."""
    return a.shape == b.shape and float(np.abs(a.astype(float) - b).mean()) < 1.0


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _rerun_executable() -> str:
    local = Path(sys.executable).with_name("rerun")
    found = str(local) if local.is_file() else shutil.which("rerun")
    if found is None:
        raise ConfigError("the `rerun` command is not installed; `pip install rerun-sdk`")
    return found


def _wait_for_port(port: int, process: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise SimulationError(f"`rerun --web-viewer` exited with code {process.returncode}")
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 0.5):
            return
        time.sleep(0.2)
    raise SimulationError(f"the Rerun web viewer did not listen on port {port} in {timeout} s")


@contextlib.contextmanager
def _served(rrd: Path) -> Iterator[str]:
    """Serve ``rrd`` with Rerun's web viewer; yield the viewer's URL."""
    web_port, grpc_port = _free_port(), _free_port()
    command = [
        _rerun_executable(), str(rrd), "--web-viewer", "--renderer", "webgl",
        "--web-viewer-port", str(web_port), "--port", str(grpc_port), "--bind", "127.0.0.1",
    ]  # fmt: skip
    env = dict(os.environ, BROWSER="true")  # never try to open a desktop browser
    process = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env
    )
    try:
        _wait_for_port(web_port, process, timeout=60.0)
        proxy = f"rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc_port}%2Fproxy"
        yield f"http://127.0.0.1:{web_port}/?url={proxy}&renderer=webgl"
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def screenshot_recording(
    rrd: str | os.PathLike[str],
    png: str | os.PathLike[str],
    *,
    wait: float = 60.0,
    size: tuple[int, int] = (1600, 900),
    chromium: str = CHROMIUM,
    loading_png: str | os.PathLike[str] | None = None,
) -> ScreenshotStats:
    """Open ``rrd`` in Rerun's web viewer in headless Chromium and save a screenshot.

    Captures the page every 5 s until :func:`blueprint_shown` holds and two
    successive captures agree (the whole file is loaded), or ``wait`` seconds
    have passed; a blueprint still drawing at ``wait`` is saved as it is.

    Args:
        rrd: the recording.
        png: the screenshot to write (atomically, only if the blueprint is shown).
        wait: longest time to wait for the viewer [s].
        size: browser viewport (width, height) [px].
        chromium: the Chromium executable.
        loading_png: also save the page 1 s after it opened (the loading
            screen), to compare against.

    Returns:
        The pixel statistics of the saved screenshot.

    Raises:
        ConfigError: if the recording, Chromium, playwright or rerun is missing.
        SimulationError: if the viewer does not show the blueprint within ``wait``
            (the last screenshot is left next to ``png`` as ``*.loading.png``).
    """
    rrd = Path(rrd)
    if not rrd.is_file():
        raise ConfigError(f"recording {rrd} does not exist")
    if not Path(chromium).is_file():
        raise ConfigError(
            f"Chromium not found at {chromium}; on Debian: `apt-get install chromium`"
        )
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as error:
        raise ConfigError(
            "playwright is not installed; `pip install 'hrpstop[viewer]'`"
        ) from error
    import base64
    import io

    from PIL import Image

    with _served(rrd) as url, sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=chromium, headless=True, args=list(CHROMIUM_ARGS)
        )
        try:
            page = browser.new_page(viewport={"width": size[0], "height": size[1]})
            # The DevTools capture, not page.screenshot(): playwright's waits for web
            # fonts, which never settle while the viewer's WebAssembly is busy.
            cdp = page.context.new_cdp_session(page)

            def capture() -> tuple[bytes, np.ndarray]:
                reply = cdp.send("Page.captureScreenshot", {"format": "png"})
                data = base64.b64decode(reply["data"])
                return data, np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))

            page.goto(url, wait_until="commit", timeout=60_000)
            start = time.monotonic()
            if loading_png is not None:
                page.wait_for_timeout(1_000)
                with atomic_path(loading_png) as tmp:
                    tmp.write_bytes(capture()[0])
            shot, stats, shown, previous = b"", None, False, None
            # Done when the blueprint is shown and two captures 5 s apart agree: the
            # viewer has read the whole file and stopped redrawing.
            while time.monotonic() - start < wait:
                page.wait_for_timeout(5_000)
                shot, pixels = capture()
                stats = image_stats(pixels)
                shown = blueprint_shown(stats)
                if shown and previous is not None and _same(previous, pixels):
                    break
                previous = pixels if shown else None
        finally:
            browser.close()
    png = Path(png)
    if not shown:
        loading = png.with_suffix(".loading.png")
        with atomic_path(loading) as tmp:
            tmp.write_bytes(shot)
        raise SimulationError(
            f"the Rerun web viewer did not show the blueprint within {wait} s "
            f"(last screenshot: {loading}, {stats.to_dict() if stats else 'none'})"
        )
    with atomic_path(png) as tmp:
        tmp.write_bytes(shot)
    assert stats is not None
    return stats
