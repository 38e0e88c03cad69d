"""Load: many concurrent scripted trainers against one teacher, over Zenoh and over REST.

Each trainer is a thread running the real trainer loop (`train_run` + `ScriptedLearner`) on
its own run. Afterwards every run's stored history is checked: epochs 0..N-1, each exactly
once, and all episodes counted once; the teacher's own `/metrics` must have seen the same
number of accepted reports. Prints summaries/s, the trainers' p50/p99 decision latency
(report sent -> assignment back) and the teacher-side p50/p99 from its histogram.
Everything on 127.0.0.1; every loop is bounded.

    python -m bench.load [--trainers 200] [--epochs 50] [--transport zenoh rest]
                         [--database-url postgresql://...] [--zenoh-workers 4]
"""

import argparse
import statistics
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
from prometheus_client.parser import text_string_to_metric_families

from schemas import Assignment, EpochSummary
from service.process import TeacherProcess
from trainer_client.loop import train_run
from trainer_client.rest import RestTeacher
from trainer_client.scripted import ScriptedLearner
from trainer_client.zenoh_client import ZenohTeacher

EPISODES_PER_EPOCH = 3  # ScriptedLearner's default


@dataclass
class LoadResult:
    """What one load run measured and what it found wrong (all zero when correct)."""

    transport: str
    trainers: int
    epochs: int
    recorded: int
    missing: int
    doubled: int
    episodes_off: int
    metrics_reports: int
    errors: list[str]
    seconds: float
    p50_ms: float
    p99_ms: float
    server_p50_ms: float
    server_p99_ms: float

    @property
    def expected(self) -> int:
        return self.trainers * self.epochs

    @property
    def per_second(self) -> float:
        return self.recorded / self.seconds

    def line(self) -> str:
        return (
            f"{self.transport}: {self.trainers} trainers x {self.epochs} epochs: "
            f"{self.recorded}/{self.expected} summaries recorded, missing {self.missing}, "
            f"doubled {self.doubled}, episodes off {self.episodes_off}, teacher counted "
            f"{self.metrics_reports}, errors {len(self.errors)}; {self.seconds:.1f} s, "
            f"{self.per_second:.0f} summaries/s; decision latency at the trainer p50 "
            f"{self.p50_ms:.2f} ms p99 {self.p99_ms:.2f} ms; in the teacher p50 "
            f"<= {self.server_p50_ms:.2f} ms p99 <= {self.server_p99_ms:.2f} ms"
        )


def new_run(url: str, epochs: int, seed: int) -> str:
    spec = {
        "curriculum": "main",
        "policy": {"kind": "adaptive"},
        "epoch_budget": epochs,
        "eval_every": 0,
        "seed": seed,
    }
    run_id = httpx.post(url + "/runs", json=spec, timeout=30).json()["id"]
    httpx.post(f"{url}/runs/{run_id}/start", timeout=30).raise_for_status()
    return run_id


class _Timed:
    """A Teacher that records how long each report took to be answered."""

    def __init__(self, inner: Any, latencies: list[float]) -> None:
        self.inner, self.latencies = inner, latencies

    def report(self, summary: EpochSummary) -> Assignment:
        started = time.perf_counter()
        answer = self.inner.report(summary)
        self.latencies.append(time.perf_counter() - started)
        return answer

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def report_histogram(url: str, transport: str) -> dict[float, float]:
    """Cumulative bucket counts of `safestep_report_seconds` for one transport."""
    text = httpx.get(url + "/metrics", timeout=30).text
    buckets: dict[float, float] = {}
    for family in text_string_to_metric_families(text):
        if family.name != "safestep_report_seconds":
            continue
        for sample in family.samples:
            if sample.name.endswith("_bucket") and sample.labels["transport"] == transport:
                buckets[float(sample.labels["le"])] = sample.value
    return buckets


def bucket_quantile(before: dict[float, float], after: dict[float, float], q: float) -> float:
    """Upper bound of the bucket holding quantile `q` of the observations between scrapes."""
    bounds = sorted(after)
    counts = [after[b] - before.get(b, 0.0) for b in bounds]
    total = counts[-1] if counts else 0.0
    for bound, count in zip(bounds, counts, strict=True):
        if total and count >= q * total:
            return bound * 1e3
    return float("nan")


def percentile(samples: list[float], q: float) -> float:
    ordered = sorted(samples)
    if not ordered:
        return float("nan")
    if q == 0.5:
        return statistics.median(ordered) * 1e3
    return ordered[max(0, int(len(ordered) * q) - 1)] * 1e3


def run_load(
    teacher: TeacherProcess, transport: str, trainers: int, epochs: int, sessions: int = 8
) -> LoadResult:
    """`trainers` threads x `epochs` epochs against `teacher`; then account for everything."""
    run_ids = [new_run(teacher.url, epochs, seed=i) for i in range(trainers)]
    if transport == "zenoh":  # a handful of sessions, as trainer hosts would share a router
        clients: list[Any] = [ZenohTeacher(teacher.zenoh) for _ in range(sessions)]
    else:
        clients = [RestTeacher(teacher.url) for _ in range(trainers)]
    latencies: list[float] = []
    errors: list[str] = []
    before = report_histogram(teacher.url, transport)

    def trainer(index: int) -> None:
        client = _Timed(clients[index % len(clients)], latencies)
        try:
            train_run(client, run_ids[index], ScriptedLearner(seed=index))
        except Exception as exc:
            errors.append(f"{run_ids[index]}: {exc!r}")

    threads = [threading.Thread(target=trainer, args=(i,)) for i in range(trainers)]
    started = time.perf_counter()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=900)
    seconds = time.perf_counter() - started
    for client in clients:
        client.close()
    after = report_histogram(teacher.url, transport)

    recorded = missing = doubled = episodes_off = 0
    with httpx.Client(base_url=teacher.url, timeout=60) as http:
        for run_id in run_ids:
            points = http.get(f"/runs/{run_id}/progression").json()["points"]
            seen = [point["epoch"] for point in points]
            recorded += len(seen)
            doubled += len(seen) - len(set(seen))
            missing += len(set(range(epochs)) - set(seen))
            episodes = http.get(f"/runs/{run_id}").json()["episodes"]
            episodes_off += abs(episodes - len(set(seen)) * EPISODES_PER_EPOCH)
    counted = after.get(float("inf"), 0.0) - before.get(float("inf"), 0.0)
    return LoadResult(
        transport=transport,
        trainers=trainers,
        epochs=epochs,
        recorded=recorded,
        missing=missing,
        doubled=doubled,
        episodes_off=episodes_off,
        metrics_reports=int(counted),
        errors=errors,
        seconds=seconds,
        p50_ms=percentile(latencies, 0.5),
        p99_ms=percentile(latencies, 0.99),
        server_p50_ms=bucket_quantile(before, after, 0.5),
        server_p99_ms=bucket_quantile(before, after, 0.99),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trainers", type=int, default=200)
    parser.add_argument("--epochs", type=int, default=50)
    parser.add_argument("--transport", nargs="+", default=["zenoh", "rest"])
    parser.add_argument("--database-url", default=None, help="default: a fresh SQLite file")
    parser.add_argument("--zenoh-workers", type=int, default=None, help="SAFESTEP_ZENOH_WORKERS")
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="safestep-load-"))
    for transport in args.transport:
        env = {"SAFESTEP_DATABASE_URL": args.database_url} if args.database_url else {}
        if args.zenoh_workers:
            env["SAFESTEP_ZENOH_WORKERS"] = str(args.zenoh_workers)
        teacher = TeacherProcess(tmp / f"load-{transport}.db", env=env).start()
        try:
            result = run_load(teacher, transport, args.trainers, args.epochs)
        finally:
            teacher.stop()
        print(result.line(), flush=True)
        for error in result.errors[:5]:
            print("  error:", error)


if __name__ == "__main__":
    main()
