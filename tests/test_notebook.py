"""The walkthrough notebook runs top to bottom in this interpreter's kernel; a failing cell fails.

The kernel is a kernelspec written for ``sys.executable`` into a temporary
Jupyter path, so the notebook runs in the same virtual environment as the tests
whatever kernels the machine has installed.
"""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
kernelspec = pytest.importorskip("ipykernel.kernelspec")

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "walkthrough.ipynb"
KERNEL = "hrpstop-test"


def test_notebook_is_committed_without_large_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    outputs = sum(len(str(c.get("outputs", ""))) for c in nb.cells if c.cell_type == "code")
    assert outputs < 20_000
    assert NOTEBOOK.stat().st_size < 100_000


def test_walkthrough_executes(tmp_path, monkeypatch):
    prefix = tmp_path / "jupyter"
    kernelspec.install(kernel_name=KERNEL, prefix=str(prefix))  # argv: sys.executable
    monkeypatch.setenv("JUPYTER_PATH", str(prefix / "share" / "jupyter"))
    out = tmp_path / "out"
    monkeypatch.setenv("HRPSTOP_NOTEBOOK_OUT", str(out))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        kernel_name=KERNEL,
        timeout=170,  # [s] per cell
        resources={"metadata": {"path": str(NOTEBOOK.parent)}},
    )
    client.execute()  # raises CellExecutionError on the first failing cell
    text = "\n".join(
        o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs
    )
    assert "t_f =" in text and "fell: False" in text
    assert "rerun " in text  # headless: points to the recording
    assert (out / "stop.rrd").stat().st_size > 0
    assert (out / "stop_zmp.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "paper_setup.npz").is_file()
