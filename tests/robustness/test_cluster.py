"""A campaign on a Dask cluster that cannot take it: a scheduler that does not answer, or has no worker, is
refused (exit 2) before anything is solved; workers that die during the run end it as failed (exit 1), within
the timeouts, with nothing written, instead of a wait that never ends."""
import os
import threading
import time

import pytest

from flexarm.app.cli import main
from flexarm.errors import ClusterError
from flexarm.robustness import campaign


def test_a_scheduler_that_does_not_answer_is_refused_before_the_plan(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed", reason="needs Dask distributed (flexarm[dask])")
    monkeypatch.setattr(campaign, "SCHEDULER_TIMEOUT", 1)
    out = tmp_path / "campaign"
    started = time.perf_counter()
    assert main(["robustness", "--quick", "--scheduler", "tcp://127.0.0.1:9", "--out", str(out)]) == 2
    said = capsys.readouterr()
    assert time.perf_counter() - started < 8
    assert "solving" not in said.out  # refused before the plan
    err = said.err.strip().splitlines()
    assert len(err) == 1 and "no Dask scheduler answered at 'tcp://127.0.0.1:9' within 1 s" in err[0]
    assert not out.exists()


def test_a_cluster_that_loses_its_workers_fails_the_run_with_nothing_written(tmp_path, capsys, monkeypatch):
    from types import SimpleNamespace

    from flexarm.app import commands, pipeline

    def lost(*args, **kwargs):
        raise ClusterError("the Dask cluster lost its workers: none for 30 s; the run failed after 3 of 9 jobs")

    # the plan is not what this holds: a stand-in of it, and the runs' cluster losing its workers
    monkeypatch.setattr(commands, "_solve_nominal", lambda *a: (SimpleNamespace(u_max=None), None,
                                                                 SimpleNamespace(xs=None, us=None)))
    monkeypatch.setattr(pipeline, "run_robustness", lost)
    out = tmp_path / "campaign"
    assert main(["robustness", "--quick", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["flexarm: failed: the Dask cluster lost its workers: none for 30 s; the run failed after 3 of 9 "
                   "jobs"]
    assert not out.exists() and not list(tmp_path.iterdir())


@pytest.mark.slow  # starts local Dask clusters
def test_a_cluster_without_workers_is_refused_and_dead_workers_end_the_map(tmp_path, capsys, monkeypatch):
    distributed = pytest.importorskip("distributed", reason="needs Dask distributed (flexarm[dask])")
    import dask

    monkeypatch.setattr(campaign, "WORKER_TIMEOUT", 1)
    with distributed.LocalCluster(n_workers=0, dashboard_address=None) as empty:
        out = tmp_path / "campaign"
        assert main(["robustness", "--quick", "--scheduler", empty.scheduler_address, "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "has no worker: none joined within 1 s" in err[0] and not out.exists()

    # a job that kills every worker it runs on: Dask's KilledWorker, not endless restarts
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as lc, \
            distributed.Client(lc) as client:
        with pytest.raises(ClusterError, match="killed every Dask worker it ran on"):
            campaign.Executor(client, None).map(os._exit, [3, 3], threaded=False)

    # workers that go away during the run and never come back
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as lc, \
            distributed.Client(lc) as client:
        threading.Timer(1.0, lambda: lc.scale(0)).start()
        started = time.perf_counter()
        with pytest.raises(ClusterError, match=r"lost its workers: none for 1 s; the run failed after 0 of 2 jobs"):
            campaign.Executor(client, None).map(time.sleep, [30, 30], threaded=False)
        assert time.perf_counter() - started < 15
