"""A Monte Carlo on Dask gives the local pool's rows exactly; a dead scheduler is an error."""

import json
import socket

import pytest

from hrpstop.robustness import backends
from hrpstop.robustness.backends import SchedulerError
from hrpstop.robustness.montecarlo import MonteCarloConfig, run_montecarlo
from hrpstop.robustness.spec import parse_spec

distributed = pytest.importorskip("distributed")

CFG = MonteCarloConfig(
    parse_spec("push=U(5,30),push_dir=U(-3.14,3.14),push_time=U(0,0.25)"),
    trials=4,
    seed=11,
    methods=("map3d", "capture-point"),
    n_steps=4,
    first_step=1,
)


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=False,
        host="127.0.0.1",
        protocol="tcp",
        dashboard_address=None,
    ) as c:
        yield c


def test_dask_cluster_rows_equal_the_local_pool_rows(cluster, tmp_path):
    address = cluster.scheduler_address
    assert address.startswith("tcp://127.0.0.1:")
    on_dask = run_montecarlo(CFG, tmp_path / "dask", scheduler=address)
    local = run_montecarlo(CFG, tmp_path / "pool", workers=2)
    assert on_dask["complete"] and local["complete"]
    assert on_dask["lines"] == local["lines"]
    a = (tmp_path / "dask" / "trials.jsonl").read_bytes()
    assert a == (tmp_path / "pool" / "trials.jsonl").read_bytes()
    assert on_dask["summary"]["run"]["backend"] == "dask"
    assert on_dask["summary"]["run"]["workers"] == 2
    for name in ("robustness.json", "robustness.md", "success_vs_push.png", "trials.csv"):
        assert (tmp_path / "dask" / name).is_file()
    strip = lambda d: {k: v for k, v in d.items() if k != "run"}  # noqa: E731
    assert strip(json.loads((tmp_path / "dask" / "robustness.json").read_text())) == strip(
        json.loads((tmp_path / "pool" / "robustness.json").read_text())
    )


def test_unreachable_scheduler_is_a_clear_error_before_any_trial(tmp_path, monkeypatch):
    monkeypatch.setattr(backends, "CONNECT_TIMEOUT", 1.0)
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    seen = []
    with pytest.raises(
        SchedulerError, match=f"cannot reach the Dask scheduler at tcp://127.0.0.1:{port}"
    ):
        run_montecarlo(CFG, tmp_path, scheduler=f"tcp://127.0.0.1:{port}", on_trial=seen.append)
    assert seen == [] and not (tmp_path / "trials.jsonl").exists()


def test_map_validation_on_dask_gives_the_pool_lines(cluster, tmp_path):
    from hrpstop.robustness.validation.config import ValidationConfig
    from hrpstop.robustness.validation.run import run_validation

    cfg = ValidationConfig(n_steps=4, step=1, tc_values=(0.4,), n_ts1=1, offsets=(0.0,))
    on_dask = run_validation(cfg, tmp_path / "dask", scheduler=cluster.scheduler_address, vls=())
    local = run_validation(cfg, tmp_path / "pool", workers=1, vls=())
    assert on_dask["complete"] and on_dask["lines"] == local["lines"]
    assert on_dask["summary"]["run"]["backend"] == "dask"
    assert on_dask["summary"]["matrix"] == local["summary"]["matrix"]
