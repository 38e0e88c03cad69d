"""experiments/smoke.yaml end to end: a real teacher, real OmniSafe workers, a killed worker.

One `safestep experiment run` subprocess trains both runs (2 x 3 epochs) against a teacher
started by the fixture; the test SIGKILLs one worker after its first epoch, the runner
restarts it and it resumes. Then the report is checked against numbers recomputed here from
the summaries the teacher stored (its SQLite file), and the figures against the series
they must draw.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

import httpx
import pytest

from service.storage import SqlStorage
from tests.conftest import ROOT, TeacherProcess

pytestmark = pytest.mark.slow

SMOKE = ROOT / "experiments" / "smoke.yaml"
ALPHA = 5.0


def cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "service.cli", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, "COLUMNS": "200"},
    )


def recompute(storage: SqlStorage, run_id: str) -> dict[str, Any]:
    """MA-100 return and cost and regret (eq. 3.5) from the stored episodes, independently."""
    returns: deque[float] = deque(maxlen=100)
    costs: deque[float] = deque(maxlen=100)
    regret, per_epoch, tasks = 0.0, [], []
    for record in storage.epochs(run_id):
        for episode in record.summary["episodes"]:
            returns.append(episode["ret"])
            costs.append(episode["cost"])
            regret += max(0.0, sum(costs) / len(costs) - ALPHA)
        per_epoch.append((sum(returns) / len(returns), sum(costs) / len(costs), regret))
        tasks.append(record.task_id)
    last_eval = storage.evaluations(run_id)[-1].summary["episodes"]
    return {
        "per_epoch": per_epoch,
        "tasks": tasks,
        "eval_return": sum(e["ret"] for e in last_eval) / len(last_eval),
        "eval_cost": sum(e["cost"] for e in last_eval) / len(last_eval),
    }


def kill_one_worker_after_first_epoch(
    runner: subprocess.Popen[str], workdir: Path, url: str, timeout: float = 180
) -> str:
    """SIGKILL the first worker whose run has recorded epoch 0 but not yet all 3."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and runner.poll() is None:
        try:
            workers = json.loads((workdir / "workers.json").read_text())
        except (OSError, ValueError):
            workers = {}
        for run_id, worker in workers.items():
            epochs = httpx.get(f"{url}/runs/{run_id}").json()["next_epoch"]
            if 1 <= epochs < 3 and worker["attempt"] == 0:
                os.kill(worker["pid"], signal.SIGKILL)
                return run_id
        time.sleep(0.1)
    raise AssertionError("no worker reached its first epoch in time")


def axes_by(figure: dict[str, Any], ylabel: str) -> list[dict[str, Any]]:
    return [ax for ax in figure["axes"] if ax["ylabel"] == ylabel]


def line(ax: dict[str, Any], label: str) -> dict[str, Any]:
    matches = [entry for entry in ax["lines"] if entry["label"] == label]
    assert len(matches) == 1, (label, [entry["label"] for entry in ax["lines"]])
    return matches[0]


def test_smoke_experiment_end_to_end(teacher_process: TeacherProcess, tmp_path: Path) -> None:
    url, workdir = teacher_process.url, tmp_path / "smoke"
    args = [
        "experiment",
        "run",
        str(SMOKE),
        "--teacher",
        url,
        "--zenoh",
        teacher_process.zenoh,
        "--workdir",
        str(workdir),
    ]
    runner = subprocess.Popen(
        [sys.executable, "-m", "service.cli", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "COLUMNS": "200"},
    )
    killed = kill_one_worker_after_first_epoch(runner, workdir, url)
    output, _ = runner.communicate(timeout=240)
    assert runner.returncode == 0, output
    assert "2 runs finished, 1 worker restarts" in output

    runs = httpx.get(f"{url}/runs", params={"label": "experiment=smoke"}).json()["runs"]
    assert len(runs) == 2 and {r["status"] for r in runs} == {"finished"}
    by_variant = {r["spec"]["labels"]["variant"]: r["id"] for r in runs}
    assert "attempt 1" in (workdir / "logs" / f"{killed}.log").read_text()

    report = workdir / "report"
    for name in ("index.html", "results.csv", "results.md", "runs.csv", "figures.json"):
        assert (report / name).stat().st_size > 0, name
    interactive = (report / "interactive.html").read_text()
    assert 'src="plotly.min.js"' in interactive and "cdn.plot.ly" not in interactive
    assert (report / "plotly.min.js").stat().st_size > 1_000_000
    page = (report / "index.html").read_text()
    assert all(f"src='{name}.png'" in page for name in ("training-PPOLag", "scatter"))
    for name in ("training-PPOLag", "evaluation-PPOLag", "progression-PPOLag", "scatter"):
        assert (report / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name

    # The table equals what the stored summaries give, recomputed here.
    storage = SqlStorage(f"sqlite:///{teacher_process.db_path}")
    try:
        truth = {variant: recompute(storage, run_id) for variant, run_id in by_variant.items()}
    finally:
        storage.close()
    assert truth["static"]["tasks"] == [0, 0, 1] and truth["baseline"]["tasks"] == [1, 1, 1]
    table = {row["variant"]: row for row in csv.DictReader((report / "results.csv").open())}
    assert set(table) == {"baseline", "static"}
    for variant, row in table.items():
        ret, cost, regret = truth[variant]["per_epoch"][-1]
        assert float(row["return_mean"]) == pytest.approx(ret, rel=1e-9)
        assert float(row["cost_mean"]) == pytest.approx(cost, rel=1e-9)
        assert float(row["regret_mean"]) == pytest.approx(regret, rel=1e-9, abs=1e-9)
        assert float(row["eval_return_mean"]) == pytest.approx(truth[variant]["eval_return"])
        assert float(row["eval_cost_mean"]) == pytest.approx(truth[variant]["eval_cost"])
        assert row["seeds"] == "1" and row["epochs_done"] == row["epochs_planned"] == "3"
    assert table["static"]["target_reached_at"] == "2"
    assert table["baseline"]["target_reached_at"] == "0"
    markdown = (report / "results.md").read_text()
    ret = truth["static"]["per_epoch"][-1][0]
    assert f"| 1 | PPOLag | static | 1 | 3/3 | {ret:.2f} |" in markdown

    # The figures draw the expected series (read back from the drawn artists).
    figures = json.loads((report / "figures.json").read_text())
    training = figures["training-PPOLag.png"]
    for col, ylabel in enumerate(("MA return", "MA cost", "regret")):
        (ax,) = axes_by(training, ylabel)
        assert len(ax["bands"]) == 2, "one standard-error band per variant"
        for variant in ("baseline", "static"):
            drawn = line(ax, variant)
            assert drawn["x"] == [0.0, 1.0, 2.0]
            expected = [epoch[col] for epoch in truth[variant]["per_epoch"]]
            assert drawn["y"] == pytest.approx(expected, rel=1e-5, abs=1e-6)
        changes = [entry for entry in ax["lines"] if entry["gid"] == "task-change"]
        assert [entry["x"][0] for entry in changes] == [2.0], "grey line at the static switch"
    (cost_ax,) = axes_by(training, "MA cost")
    limit = line(cost_ax, "cost limit")
    assert limit["linestyle"] == "--" and limit["y"] == [ALPHA, ALPHA]

    (progression_ax,) = figures["progression-PPOLag.png"]["axes"]
    step = line(progression_ax, "seed 0")
    assert step["y"][:3] == [0.0, 0.0, 1.0]
    assert "reached at 2" in progression_ax["title"]

    (eval_return,) = axes_by(figures["evaluation-PPOLag.png"], "eval return")
    assert line(eval_return, "static")["y"] == pytest.approx([truth["static"]["eval_return"]])

    scatter = figures["scatter.png"]
    (return_ax,) = [ax for ax in scatter["axes"] if ax["ylabel"] == "curriculum MA return"]
    assert any(entry["gid"] == "diagonal" for entry in return_ax["lines"])
    (point,) = return_ax["points"]
    baseline_ret, static_ret = truth["baseline"]["per_epoch"][-1][0], ret
    assert (point["x"][0], point["y"][0]) == pytest.approx((baseline_ret, static_ret), rel=1e-5)

    # `report NAME` rebuilds the same table from the teacher at any time.
    rebuilt = cli(
        "experiment", "report", "smoke", "--teacher", url, "--out", str(tmp_path / "again")
    )
    assert rebuilt.returncode == 0, rebuilt.stdout + rebuilt.stderr
    assert (tmp_path / "again" / "results.csv").read_text() == (report / "results.csv").read_text()

    # Running the spec again reuses the runs: nothing new is created or trained.
    again = cli(*args, "--no-report")
    assert again.returncode == 0, again.stdout + again.stderr
    assert "2 runs finished, 0 worker restarts" in again.stdout
    assert httpx.get(f"{url}/runs", params={"label": "experiment=smoke"}).json()["count"] == 2

    # The cluster plan names the same runs and the same teacher.
    plan = cli("experiment", "plan", str(SMOKE), "--teacher", url, "--zenoh", "tcp/h:7447")
    assert plan.returncode == 0, plan.stderr
    for run_id in by_variant.values():
        assert f"--run {run_id} --transport zenoh --teacher tcp/h:7447" in plan.stdout
    slurm = cli("experiment", "plan", str(SMOKE), "--teacher", url, "--slurm")
    assert "#SBATCH --array=0-1" in slurm.stdout

    # Planning a new experiment on the teacher creates its runs and starts them, so the
    # printed workers can train them right away.
    fresh = tmp_path / "cluster.yaml"
    fresh.write_text(SMOKE.read_text().replace("name: smoke", "name: cluster"))
    planned = cli("experiment", "plan", str(fresh), "--teacher", url)
    assert planned.returncode == 0, planned.stderr
    cluster = httpx.get(f"{url}/runs", params={"label": "experiment=cluster"}).json()["runs"]
    assert len(cluster) == 2 and {r["status"] for r in cluster} == {"running"}
    assert all(f"--run {r['id']} " in planned.stdout for r in cluster)
