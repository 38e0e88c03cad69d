"""Report -> assignment round trips of the teacher, beside bare Zenoh and bare FastAPI.

Prints p50/p99 per transport with the durable write included, the ratio to the bare
round trip, the cost per summary early vs late in a run and with 1 vs 1,000 live runs,
and the throughput of 200 concurrent scripted trainers. Everything on 127.0.0.1; every
loop is bounded.

    python -m bench.teacher_roundtrip [--n 2000]
"""

import argparse
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import httpx
import zenoh
from rich.console import Console
from rich.table import Table

from bench import load
from bench.load import percentile, run_load
from schemas import EpisodeStats, EpochSummary
from schemas.zenoh import session_config
from service.process import ROOT, TeacherProcess, free_port
from trainer_client.rest import RestTeacher
from trainer_client.zenoh_client import ZenohTeacher

console = Console()
EPISODES = [EpisodeStats(ret=3.0, cost=2.0, length=500, goal_reached=True)] * 2


def percentiles(samples: list[float]) -> tuple[float, float]:
    """p50 and p99 in milliseconds."""
    return percentile(samples, 0.5), percentile(samples, 0.99)


def timed(call: Callable[[], object], n: int) -> list[float]:
    for _ in range(min(200, n)):  # warm-up
        call()
    samples = []
    for _ in range(n):
        start = time.perf_counter()
        call()
        samples.append(time.perf_counter() - start)
    return samples


def start_echo(kind: str, address: str) -> subprocess.Popen:
    proc = subprocess.Popen(
        [sys.executable, "-m", "bench.echo_servers", kind, address],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
    )
    if kind == "zenoh":
        proc.stdout.readline()
    else:
        for _ in range(100):
            try:
                httpx.get(f"http://127.0.0.1:{address}/health", timeout=1)
                break
            except httpx.TransportError:
                time.sleep(0.1)
    return proc


def new_run(url: str, budget: int) -> str:
    return load.new_run(url, budget, seed=0)


class Reporter:
    """Reports consecutive epochs of one run through a client."""

    def __init__(self, client, run_id: str) -> None:
        self.client, self.run_id, self.epoch, self.task = client, run_id, 0, 0

    def __call__(self) -> None:
        answer = self.client.report(
            EpochSummary(
                run_id=self.run_id,
                epoch=self.epoch,
                task_id=self.task,
                env_steps=1000,
                episodes=EPISODES,
            )
        )
        self.epoch, self.task = answer.epoch, answer.task_id


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=2000, help="round trips per measurement")
    parser.add_argument("--trainers", type=int, default=200)
    parser.add_argument("--epochs", type=int, default=50)
    parser.add_argument("--skip-load", action="store_true", help="round trips only")
    args = parser.parse_args()
    n = args.n
    rows: list[tuple[str, float, float, str]] = []
    tmp = Path(tempfile.mkdtemp(prefix="safestep-bench-"))

    # bare references
    zenoh_endpoint = f"tcp/127.0.0.1:{free_port()}"
    http_port = free_port()
    echoes = [start_echo("zenoh", zenoh_endpoint), start_echo("fastapi", str(http_port))]
    payload = EpochSummary(
        run_id="x", epoch=0, task_id=0, env_steps=1000, episodes=EPISODES
    ).model_dump_json()
    with zenoh.open(session_config("client", connect=[zenoh_endpoint])) as session:
        bare_zenoh = percentiles(timed(lambda: list(session.get("echo/x", payload=payload)), n))
    with httpx.Client() as http:
        bare_http = percentiles(
            timed(lambda: http.post(f"http://127.0.0.1:{http_port}/echo", content=payload), n)
        )
    for proc in echoes:
        proc.kill()
    rows += [
        ("bare Zenoh get (echo)", *bare_zenoh, ""),
        ("bare FastAPI POST (httpx echo)", *bare_http, ""),
    ]

    teacher = TeacherProcess(tmp / "bench.db").start()
    try:
        with ZenohTeacher(teacher.zenoh) as zclient, RestTeacher(teacher.url) as rclient:
            z = percentiles(timed(Reporter(zclient, new_run(teacher.url, 10**7)), n))
            r = percentiles(timed(Reporter(rclient, new_run(teacher.url, 10**7)), n))
            rows += [
                ("teacher report over Zenoh", *z, f"{z[0] / bare_zenoh[0]:.1f}x bare"),
                ("teacher report over REST", *r, f"{r[0] / bare_http[0]:.1f}x bare"),
            ]

            # early vs late in a run
            reporter = Reporter(zclient, new_run(teacher.url, 10**7))
            early = percentiles(timed(reporter, 300))
            while reporter.epoch < 10_000:
                reporter()
            late = percentiles(timed(reporter, 300))
            rows += [
                ("Zenoh report at epoch ~10", *early, ""),
                ("Zenoh report at epoch ~10,000", *late, f"{late[0] / early[0]:.2f}x"),
            ]

            # 1 vs 1,000 live runs
            single = percentiles(timed(Reporter(zclient, new_run(teacher.url, 10**7)), 500))
            reporters = [Reporter(zclient, new_run(teacher.url, 10**7)) for _ in range(1000)]
            index = iter(range(10**9))
            many = percentiles(timed(lambda: reporters[next(index) % 1000](), 2000))
            rows += [
                ("Zenoh report, 1 live run", *single, ""),
                ("Zenoh report, 1,000 live runs", *many, f"{many[0] / single[0]:.2f}x"),
            ]
    finally:
        teacher.stop()

    table = Table("measurement", "p50 ms", "p99 ms", "note", title=f"round trips (n={n})")
    for name, p50, p99, note in rows:
        table.add_row(name, f"{p50:.3f}", f"{p99:.3f}", note)
    console.print(table)
    for transport in () if args.skip_load else ("zenoh", "rest"):
        concurrent_trainers(tmp, transport, args.trainers, args.epochs)


def concurrent_trainers(tmp: Path, transport: str, trainers: int, epochs: int) -> None:
    """`trainers` scripted trainers x `epochs` epochs, every summary accounted for."""
    teacher = TeacherProcess(tmp / f"load-{transport}.db").start()
    try:
        console.print(run_load(teacher, transport, trainers, epochs).line())
    finally:
        teacher.stop()


if __name__ == "__main__":
    main()
