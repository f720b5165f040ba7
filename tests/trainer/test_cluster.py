"""The Dask back end (trainer.workers.cluster): same results and result format as the local pool, no evaluation lost
when a worker dies, a clear error without Dask, and the CLI options that select it."""

from __future__ import annotations

import functools
import io
import json
import math
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

distributed = pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")

from trainer.optimisers.ga import GAConfig, GeneticAlgorithm  # noqa: E402
from trainer.runs.config import TrainConfig, load_template, worker_specs  # noqa: E402
from trainer.runs.training import run_training  # noqa: E402
from trainer.trials.fitness import TrialResult  # noqa: E402
from trainer.workers.cluster import LOCAL_SCHEDULER_KWARGS, ClusterError, DaskPool, make_pool  # noqa: E402
from trainer.workers.cluster_worker import stub_pids, worker_pid  # noqa: E402
from trainer.workers.pool import WorkerPool  # noqa: E402
from trainer.workers.worker import EvalTask, ServerAddress, WorkerSpec  # noqa: E402

pytestmark = pytest.mark.slow

TRIAL_S = 1.0


def _spec(trial_s: float = TRIAL_S) -> WorkerSpec:
    cfg = TrainConfig(workers=1, trial_duration_s=trial_s)
    return worker_specs(cfg, load_template(cfg))[0]


def _tasks(n: int, seed: int = 3) -> list[EvalTask]:
    pop = GeneticAlgorithm(GAConfig(population_size=n), np.random.default_rng(seed)).ask()
    return [EvalTask(i, 0, i, 0, tuple(float(g) for g in genes)) for i, genes in enumerate(pop)]


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """A running 2-worker cluster the pools connect to by address (as to a remote one)."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, scheduler_kwargs=LOCAL_SCHEDULER_KWARGS) as c:
        yield c


# -- choosing the back end -------------------------------------------------------------------
def test_local_back_end_does_not_import_dask() -> None:
    code = ("import sys; from trainer.workers.cluster import make_pool; from trainer.runs.training import TrainConfig, "
            "load_template, worker_specs; cfg = TrainConfig(workers=2); "
            "p = make_pool('local', worker_specs(cfg, load_template(cfg))); "
            "print(type(p).__name__, 'distributed' in sys.modules, 'dask' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.split() == ["WorkerPool", "False", "False"]


def test_missing_dask_gives_one_line_error_naming_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # makes `import distributed` raise ImportError
    pool = make_pool("dask", [_spec()])
    with pytest.raises(ClusterError) as err:
        pool.start()
    assert "pip install 'tfswalk[cluster]'" in str(err.value)
    assert "\n" not in str(err.value)


def test_make_pool_rejects_unknown_back_ends_and_given_servers_on_dask() -> None:
    spec = _spec()
    with pytest.raises(ValueError, match="unknown back end"):
        make_pool("ray", [spec])
    with pytest.raises(ValueError, match="dask"):
        make_pool("local", [spec], cluster_address="tcp://127.0.0.1:8786")
    served = WorkerSpec(trial=spec.trial, gait_template=spec.gait_template,
                        server=ServerAddress("127.0.0.1", 3100, 3200))
    with pytest.raises(ValueError, match="--server"):
        make_pool("dask", [served])
    assert isinstance(make_pool("dask", [spec, spec]), DaskPool)
    assert make_pool("dask", [spec, spec]).size == 2


def test_unreachable_scheduler_is_a_cluster_error() -> None:
    from server_stub.launcher import find_free_port

    pool = DaskPool(f"tcp://127.0.0.1:{find_free_port()}", None, _spec(), connect_timeout_s=1.0)
    with pytest.raises(ClusterError, match="cannot reach the Dask scheduler"):
        pool.start()


# -- evaluating ---------------------------------------------------------------------------------
def test_dask_results_have_the_local_pools_format_and_their_stubs_stop_on_close(cluster: Any) -> None:
    tasks = _tasks(4)
    with WorkerPool([_spec()] * 2) as local:
        local_out = {t.individual: r for t, r in local.evaluate(tasks)}
    with DaskPool(cluster.scheduler_address, None, _spec()) as pool:
        assert pool.size == 2
        dask_out = {t.individual: r for t, r in pool.evaluate(tasks)}
        stubs = [pid for pids in pool.client.run(stub_pids, pool.plugin_name).values() for pid in pids]
        workers = set(pool.client.run(worker_pid).values())
    assert sorted(dask_out) == sorted(local_out) == [0, 1, 2, 3]
    for i in dask_out:
        assert type(dask_out[i].outcome) is type(local_out[i].outcome) is TrialResult
    assert {r.worker_pid for r in dask_out.values()} <= workers
    assert pool.stats.evaluations == 4 and pool.stats.resubmitted == 0
    assert len(stubs) == 2
    assert not [pid for pid in stubs if _alive(pid)]


def test_a_failing_future_is_resubmitted_then_answered_with_an_error_result(cluster: Any) -> None:
    good = _spec()
    broken = WorkerSpec(trial=good.trial, gait_template={"not": "a gait"})  # the session cannot be made
    tasks = _tasks(2)
    with DaskPool(cluster.scheduler_address, None, broken, max_resubmits=2) as pool:
        out = list(pool.evaluate(tasks))
    assert sorted(t.task_id for t, _ in out) == [0, 1]
    for _, result in out:
        assert result.error is not None and math.isnan(result.fitness)
        assert result.attempts == 3
    assert pool.stats.resubmitted == 4
    assert pool.stats.failed == 2


class _WorkerKiller(threading.Thread):
    """Kills one Dask worker process with a trial in flight, once the first result is in.

    It polls the scheduler from its own thread: at the moment the pool yields a result, both workers may
    have just finished (trials of equal length finish together), so a check made there can find none busy.
    """

    def __init__(self, client: Any, plugin_name: str) -> None:
        super().__init__(daemon=True)
        self.client, self.plugin_name = client, plugin_name
        self.armed, self.stop = threading.Event(), threading.Event()
        self.killed_pid: int | None = None
        self.victim_stubs: list[Any] = []

    def run(self) -> None:
        self.armed.wait()
        while not self.stop.is_set() and self.killed_pid is None:
            busy = [addr for addr, keys in self.client.processing().items() if keys]
            if busy:
                victim = busy[0]
                pids = self.client.run(stub_pids, self.plugin_name, workers=[victim])[victim]
                if pids:  # the victim's session is up: its stub must die with it
                    self.victim_stubs = [psutil.Process(pid) for pid in pids]
                    self.killed_pid = self.client.run(worker_pid, workers=[victim])[victim]
                    os.kill(self.killed_pid, signal.SIGKILL)  # a worker process of the fixture's cluster
                    return
            self.stop.wait(0.02)


def test_killing_a_worker_mid_generation_loses_no_evaluation(cluster: Any) -> None:
    spec = _spec(2.0)
    make_spec = functools.partial(WorkerSpec, trial=spec.trial, gait_template=spec.gait_template,
                                  stub=spec.stub)  # a callable run on each worker
    tasks: list[EvalTask] = []
    for t in _tasks(6):
        tasks += [EvalTask(len(tasks) + r, 0, t.individual, r, t.genes) for r in range(2)]
    results: list[tuple[EvalTask, dict[str, Any]]] = []
    left_behind: list[Any] = []
    killer: _WorkerKiller | None = None
    try:
        with DaskPool(cluster.scheduler_address, None, make_spec) as pool:
            killer = _WorkerKiller(pool.client, pool.plugin_name)
            killer.start()
            for task, result in pool.evaluate(tasks):
                results.append((task, result))
                killer.armed.set()
            killer.stop.set()
            killer.join(timeout=30.0)
            remaining = set(pool.client.run(worker_pid).values())
        _, left_behind = psutil.wait_procs(killer.victim_stubs, timeout=10.0)  # a stub dies with its worker
    finally:
        if killer is not None:
            killer.armed.set()
            killer.stop.set()
        for proc in left_behind:
            proc.kill()
    assert killer.killed_pid is not None and killer.killed_pid not in remaining
    assert not left_behind
    keys = sorted((t.individual, t.repeat) for t, _ in results)
    assert keys == sorted((t.individual, t.repeat) for t in tasks)
    assert not [r for _, r in results if r.error is not None]


# -- the training loop and the CLI ----------------------------------------------------------------
def _train(out: Path, backend: str) -> dict[tuple[int, int, int], dict[str, Any]]:
    cfg = TrainConfig(generations=2, population=4, seed=5, trial_duration_s=TRIAL_S, workers=2, final_repeats=1)
    run_training(cfg, out, stream=io.StringIO(), backend=backend)
    rows = [json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines() if line.strip()]
    return {(r["generation"], r["individual"], r["repeat"]): r for r in rows}


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[Any, Any], dict[Any, Any]]:
    root = tmp_path_factory.mktemp("train")
    return _train(root / "local", "local"), _train(root / "dask", "dask")


def test_training_on_a_dask_local_cluster_logs_every_trial_of_the_local_run(trained: tuple[dict, dict]) -> None:
    local, dask = trained
    assert sorted(dask) == sorted(local)
    assert len(dask) == 2 * 4
    for key in dask:
        if key[0] == 0:  # the first generation's genes depend on the seed alone
            assert dask[key]["genes"] == local[key]["genes"]
        assert math.isfinite(dask[key]["fitness"])


def test_training_on_dask_gives_the_local_back_ends_results_for_the_same_seed(trained: tuple[dict, dict]) -> None:
    local, dask = trained
    assert {k: (v["genes"], v["fitness"]) for k, v in dask.items()} == \
        {k: (v["genes"], v["fitness"]) for k, v in local.items()}


def _cli_kwargs(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, *args: str) -> tuple[int, str, dict[str, Any]]:
    import trainer.runs.restarts
    from trainer.commands.train_evaluate import train

    seen: dict[str, Any] = {}

    def fake_run_training(cfg: TrainConfig, target: str, **kwargs: Any) -> dict[str, Any]:
        seen.update(kwargs)
        Path(target).mkdir(parents=True, exist_ok=True)
        (Path(target) / "report.txt").write_text("report\n")
        return {}

    monkeypatch.setattr(trainer.runs.restarts, "train", fake_run_training)  # what tfswalk train calls
    res = CliRunner().invoke(train, ["--out", str(tmp_path / "run"), *args])
    return res.exit_code, res.output, seen


def test_cli_cluster_address_implies_the_dask_back_end(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    code, _, seen = _cli_kwargs(monkeypatch, tmp_path, "--cluster", "tcp://10.0.0.5:8786")
    assert code == 0
    assert (seen["backend"], seen["cluster_address"]) == ("dask", "tcp://10.0.0.5:8786")
    code, _, seen = _cli_kwargs(monkeypatch, tmp_path, "--backend", "dask")
    assert (code, seen["backend"], seen["cluster_address"]) == (0, "dask", None)
    code, _, seen = _cli_kwargs(monkeypatch, tmp_path)
    assert (code, seen["backend"]) == (0, "local")


def test_cli_refuses_contradicting_back_end_options(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    code, output, seen = _cli_kwargs(monkeypatch, tmp_path, "--backend", "local", "--cluster", "tcp://h:8786")
    assert code == 2 and "--cluster" in output and not seen
    code, output, seen = _cli_kwargs(monkeypatch, tmp_path, "--backend", "dask", "--server", "127.0.0.1:3100:3200")
    assert code == 2 and "--server" in output and not seen
