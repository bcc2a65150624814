"""A real Dask cluster started with Dask's own command-line tools runs a sweep bit for bit like this process."""

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")

from prlle_pin.model.population import draw_population, fit_population  # noqa: E402
from prlle_pin.studies.population_sweep import population_sweep, sweep_spec  # noqa: E402


def _dask(*args):
    return [str(Path(sys.executable).with_name("dask")), *args]


@pytest.fixture
def cluster(tmp_path):
    """A scheduler and two single-threaded workers on loopback, stopped and reaped afterwards."""
    scheduler_file = tmp_path / "scheduler.json"
    procs = []
    logs = [open(tmp_path / f"log{i}.txt", "w") for i in range(3)]  # noqa: SIM115
    try:
        procs.append(
            subprocess.Popen(
                _dask(
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(scheduler_file),
                ),
                stdout=logs[0],
                stderr=subprocess.STDOUT,
            )
        )
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in (1, 2):
            procs.append(
                subprocess.Popen(
                    _dask(
                        "worker",
                        address,
                        "--host",
                        "127.0.0.1",
                        "--nworkers",
                        "1",
                        "--nthreads",
                        "1",
                        "--no-dashboard",
                        "--death-timeout",
                        "60",
                    ),
                    stdout=logs[i],
                    stderr=subprocess.STDOUT,
                )
            )
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
            assert len(client.scheduler_info()["workers"]) == 2
        yield address
    finally:
        # the workers first, while their scheduler still answers: stopped together, each nanny
        # waits 8 s for its worker process to give up on the scheduler before killing it
        for group in (procs[1:], procs[:1]):
            for proc in group:
                proc.terminate()
            for proc in group:
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(timeout=10)
        for log in logs:
            log.close()


@pytest.mark.slow  # starts a scheduler and two workers; quick: test_reproduce's local Dask cluster
def test_cluster_results_equal_local_bit_for_bit(cluster, tmp_path):
    """runs.csv from the two-worker cluster equals the in-process sweep's byte for byte (floats written by repr)."""
    drawn, rejected = draw_population("age=8-12,n=5,seed=9")
    fits, unfit = fit_population(drawn)
    children = [(k.name, k) for k in fits]
    args = ([0.0, 0.4], {}, (12.0, 2.0))  # levels, run keywords, (duration, settle)
    local = population_sweep(
        children, *args, tmp_path / "local", sweep_spec(x=1), unfit=unfit, plots=False
    )
    remote = population_sweep(
        children,
        *args,
        tmp_path / "remote",
        sweep_spec(x=1),
        unfit=unfit,
        plots=False,
        scheduler=cluster,
    )
    assert len(local) == len(children) * 2
    assert (tmp_path / "remote" / "runs.csv").read_bytes() == (
        tmp_path / "local" / "runs.csv"
    ).read_bytes()
    assert (tmp_path / "remote" / "summary.csv").read_bytes() == (
        tmp_path / "local" / "summary.csv"
    ).read_bytes()
    assert [r["child"] for r in remote] == [r["child"] for r in local]
