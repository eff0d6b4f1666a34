"""The batch on Dask distributed: a job on a LocalCluster of two worker processes, one of
which is SIGKILLed mid-way; the scheduler runs its tasks again elsewhere and every task is
committed exactly once into the job's folder."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from collections import Counter
from pathlib import Path

import pytest

from rsl_bridge.batch import store
from rsl_bridge.batch.job import make_job
from rsl_bridge.batch.run import run_job

distributed = pytest.importorskip("distributed")
SEED = Path(__file__).parent / "seed"
pytestmark = pytest.mark.bpy


def _done(out: Path) -> list[dict]:
    return [e for e in store.read_events(out / "events.jsonl") if e.get("event") == "done"]


def test_a_job_on_two_dask_workers_survives_a_lost_worker(tmp_path: Path) -> None:
    from distributed import Client, LocalCluster

    out = tmp_path / "out"
    shaders = [str(SEED / f"{n}.sl") for n in ("plastic", "ramp", "band", "lines", "disk")]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        job = make_job({"shaders": shaders, "scenes": ["plane", "sphere"], "sizes": [24],
                        "output": str(out), "dask": cluster.scheduler_address,
                        "root": tmp_path})
        codes: list[int] = []
        runner = threading.Thread(target=lambda: codes.append(run_job(job)))
        runner.start()
        deadline = time.monotonic() + 240
        while not _done(out) and time.monotonic() < deadline:
            time.sleep(0.02)
        pids = client.run(os.getpid)
        assert len(pids) == 2
        os.kill(next(iter(pids.values())), signal.SIGKILL)  # a lost worker, mid-way
        at_kill = len(_done(out))
        runner.join(300)
        assert not runner.is_alive()
    assert codes == [0]
    assert 1 <= at_kill < 10
    results = json.loads((out / "results.json").read_text())
    assert results["tasks"] == results["done"] == 10
    counts = Counter(e["id"] for e in _done(out))
    assert len(counts) == 10 and set(counts.values()) == {1}
    for rec in results["results"]:
        assert rec["worker"] == "dask" and (out / rec["image"]).stat().st_size > 100
    assert (out / "contact_sheet.png").is_file()
