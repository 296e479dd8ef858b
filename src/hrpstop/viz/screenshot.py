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
import signal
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
MIN_SERIES_PIXELS = 0.002
"""Least fraction of the plot area each of the measured and reference ZMP curves covers."""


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
        measured_pixels: fraction of the plot area (the right 38 % of the
            image, 6-78 % of its height) drawn in the measured-ZMP red.
        reference_pixels: the same for the reference-ZMP blue.
    """

    width: int
    height: int
    distinct_colors: int
    busy_columns: float
    busy_rows: float
    measured_pixels: float
    reference_pixels: float

    def to_dict(self) -> dict[str, float]:
        """Plain values."""
        return {
            "width": self.width,
            "height": self.height,
            "distinct_colors": self.distinct_colors,
            "busy_columns": self.busy_columns,
            "busy_rows": self.busy_rows,
            "measured_pixels": self.measured_pixels,
            "reference_pixels": self.reference_pixels,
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
    plots = rgb[int(0.06 * h) : int(0.78 * h), int(0.62 * w) :].astype(int)
    r, g, b = plots[..., 0], plots[..., 1], plots[..., 2]
    red = (r > 180) & (g < 110) & (b < 110)  # COLOR_MEASURED (230, 60, 40)
    blue = (b > 170) & (r < 110) & (g < 150)  # COLOR_REFERENCE (40, 90, 230)
    return ScreenshotStats(
        width=w,
        height=h,
        distinct_colors=int(np.unique(keys).size),
        busy_columns=float(np.mean(cols)),
        busy_rows=float(np.mean(rows)),
        measured_pixels=float(red.mean()),
        reference_pixels=float(blue.mean()),
    )


def blueprint_shown(stats: ScreenshotStats) -> bool:
    """Whether a screenshot shows the blueprint with its data, not the loading screen.

    The loading screen ("Loading data source", a spinner on a plain page) and
    a blueprint whose data has not arrived (empty plot grids) have no
    coloured curves. The loaded blueprint's ZMP plots (right-hand column)
    draw the measured ZMP in red and the reference in blue: both must cover
    at least :data:`MIN_SERIES_PIXELS` of the plot area. Calibrated on
    screenshots of a 4-step stop trial: loading screen 0 / 0, empty plots
    0 / 0, first 0.1 s loaded 0.004 / 0.003, fully loaded 0.013 / 0.009.
    """
    return (
        stats.measured_pixels >= MIN_SERIES_PIXELS and stats.reference_pixels >= MIN_SERIES_PIXELS
    )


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
def _file_server(path: Path) -> Iterator[str]:
    """Serve the one file ``path`` over HTTP on a free local port; yield its URL."""
    import functools
    import tempfile
    import threading
    from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer

    class Handler(SimpleHTTPRequestHandler):
        def end_headers(self) -> None:
            self.send_header("Access-Control-Allow-Origin", "*")  # the viewer is another port
            super().end_headers()

        def log_message(self, *args: object) -> None:
            pass

    with tempfile.TemporaryDirectory(prefix="hrpstop-rrd-") as folder:
        name = "recording.rrd"
        os.symlink(path.resolve(), Path(folder) / name)  # only this file is reachable
        server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory=folder))
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        try:
            yield f"http://127.0.0.1:{server.server_address[1]}/{name}"
        finally:
            server.shutdown()
            server.server_close()


@contextlib.contextmanager
def _served(rrd: Path) -> Iterator[str]:
    """Host Rerun's web viewer for ``rrd``; yield the URL that opens the recording.

    ``rerun PATH --web-viewer`` hosts the viewer and streams the file over its
    gRPC proxy; the page is pointed at the same file over plain HTTP instead,
    which loaded a 4-step trial in about 150 s here where the proxy had shown
    none of its data after 150 s (a loaded 2-core machine, no GPU).
    """
    from urllib.parse import quote

    web_port, grpc_port = _free_port(), _free_port()
    command = [
        _rerun_executable(), str(rrd), "--web-viewer", "--renderer", "webgl",
        "--web-viewer-port", str(web_port), "--port", str(grpc_port), "--bind", "127.0.0.1",
    ]  # fmt: skip
    env = dict(os.environ, BROWSER="true")  # never try to open a desktop browser
    # A session of its own: the `rerun` script starts the viewer binary as a child,
    # and ending the script alone would leave the binary serving.
    process = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
        start_new_session=True,
    )  # fmt: skip
    try:
        with _file_server(rrd) as file_url:
            _wait_for_port(web_port, process, timeout=60.0)
            yield f"http://127.0.0.1:{web_port}/?url={quote(file_url, safe='')}&renderer=webgl"
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def screenshot_recording(
    rrd: str | os.PathLike[str],
    png: str | os.PathLike[str],
    *,
    wait: float = 300.0,
    size: tuple[int, int] = (1280, 720),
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
        raise ConfigError("playwright is not installed; `pip install 'hrpstop[viewer]'`") from error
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
    return stats  # type: ignore[return-value]  # shown implies a capture
