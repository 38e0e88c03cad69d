"""Three hosts on one machine: network namespaces joined by veth pairs (iproute2).

The teacher runs in namespace T, listening for Zenoh only on its two veth addresses; one
scripted trainer runs in namespace A and one in B, each reaching T through its own link
and nothing else (no loopback path exists between namespaces). Mid-run, A's link is cut
for longer than Zenoh's 10 s lease, so both ends drop the session, then restored: A must
reconnect and resume, B must not notice, and both runs must end identical to an
uninterrupted run, every epoch recorded once.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from schemas import RunCreate
from service.app import build_teacher
from service.settings import Settings
from tests.conftest import ROOT, TeacherProcess, free_port
from tests.integration.test_scripted_runs import RUN, drive, history, new_run

OUTAGE_SECONDS = 12.0  # past the 10 s lease: the session is lost, not just delayed
CUT_AT_EPOCH = 30
TOKEN = "netns-test-token"


def ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True, timeout=20)


@dataclass
class Hosts:
    """Namespace names and the teacher's address on each trainer's link."""

    teacher: str
    trainers: dict[str, str]  # trainer namespace -> teacher address seen from it
    links: dict[str, str] = field(default_factory=dict)  # trainer namespace -> T-side device


@pytest.fixture
def hosts() -> Iterator[Hosts]:
    unavailable = pytest.fail if os.environ.get("CI") == "true" else pytest.skip
    if os.geteuid() != 0:
        unavailable("network namespaces need root")
    tag = f"ss{os.getpid() % 100000}"
    names = [f"{tag}t", f"{tag}a", f"{tag}b"]
    try:
        ip("netns", "add", names[0])
    except (OSError, subprocess.CalledProcessError) as exc:
        unavailable(f"cannot create a network namespace here: {getattr(exc, 'stderr', exc)}")
    created = [names[0]]
    try:
        result = Hosts(teacher=names[0], trainers={})
        for index, host in enumerate(names[1:], start=1):
            ip("netns", "add", host)
            created.append(host)
            teacher_dev, host_dev = f"t{index}{tag}"[:15], f"h{index}{tag}"[:15]
            ip(
                "link",
                "add",
                teacher_dev,
                "netns",
                names[0],
                "type",
                "veth",
                "peer",
                "name",
                host_dev,
                "netns",
                host,
            )
            ip("-n", names[0], "addr", "add", f"10.251.{index}.1/24", "dev", teacher_dev)
            ip("-n", host, "addr", "add", f"10.251.{index}.2/24", "dev", host_dev)
            for ns, dev in ((names[0], teacher_dev), (host, host_dev), (host, "lo")):
                ip("-n", ns, "link", "set", dev, "up")
            result.trainers[host] = f"10.251.{index}.1"
            result.links[host] = teacher_dev
        ip("-n", names[0], "link", "set", "lo", "up")
        yield result
    finally:
        for ns in reversed(created):
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=20)


class Trainer:
    """A trainer process in a namespace; its per-epoch lines are collected with times."""

    def __init__(self, host: str, connect: str, run_id: str, checkpoints: Path) -> None:
        command = [
            "ip",
            "netns",
            "exec",
            host,
            sys.executable,
            "-m",
            "tests.ops.netns_trainer",
            "--connect",
            connect,
            "--run",
            run_id,
            "--token",
            TOKEN,
            "--checkpoints",
            str(checkpoints),
        ]
        self.proc = subprocess.Popen(
            command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        self.lines: list[dict] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(json.loads(line))

    def epochs(self) -> list[tuple[int, float]]:
        return [(line["epoch"], line["t"]) for line in list(self.lines) if "epoch" in line]

    def wait_for_epoch(self, epoch: int, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not any(e >= epoch for e, _ in self.epochs()):
            assert self.proc.poll() is None, self.proc.stderr.read()[-3000:]
            assert time.monotonic() < deadline, f"trainer did not reach epoch {epoch}"
            time.sleep(0.02)

    def finish(self, timeout: float) -> dict:
        try:
            self.proc.wait(timeout=timeout)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        self._reader.join(timeout=5)
        assert self.proc.returncode == 0, self.proc.stderr.read()[-3000:]
        return self.lines[-1]


def test_trainer_link_cut_and_restored_across_namespaces(
    hosts: Hosts, tmp_path: Path, shared_teacher: TeacherProcess
) -> None:
    reference = new_run(shared_teacher.url)
    drive("rest", shared_teacher, reference)
    expected = history(shared_teacher.url, reference)

    db = tmp_path / "teacher.db"
    settings = Settings(database_url=f"sqlite:///{db}", zenoh_enabled=False)
    setup = build_teacher(settings)
    runs = {}
    for host in hosts.trainers:
        runs[host] = setup.create_run(RunCreate.model_validate(RUN)).id
        setup.start_run(runs[host])
    setup.storage.close()

    port = 7447
    listen = [f"tcp/{address}:{port}" for address in hosts.trainers.values()]
    env = {
        **os.environ,
        "SAFESTEP_DATABASE_URL": f"sqlite:///{db}",
        "SAFESTEP_PORT": str(free_port()),  # REST stays on T's own loopback
        "SAFESTEP_ZENOH_LISTEN": json.dumps(listen),
        "SAFESTEP_API_TOKEN": TOKEN,  # the teacher refuses non-loopback binds without it
    }
    log = (tmp_path / "teacher.log").open("wb")
    teacher = subprocess.Popen(
        [
            "ip",
            "netns",
            "exec",
            hosts.teacher,
            sys.executable,
            "-m",
            "service.cli",
            "serve",
            "--log-level",
            "warning",
        ],
        cwd=ROOT,
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    trainers: dict[str, Trainer] = {}
    try:
        for host, address in hosts.trainers.items():
            checkpoints = tmp_path / host
            trainers[host] = Trainer(host, f"tcp/{address}:{port}", runs[host], checkpoints)
        cut_host, other_host = list(hosts.trainers)
        cut, other = trainers[cut_host], trainers[other_host]
        cut.wait_for_epoch(CUT_AT_EPOCH, timeout=90)

        cut_at = time.time()
        ip("-n", hosts.teacher, "link", "set", hosts.links[cut_host], "down")
        time.sleep(OUTAGE_SECONDS)
        restored_at = time.time()
        ip("-n", hosts.teacher, "link", "set", hosts.links[cut_host], "up")

        cut_last, other_last = cut.finish(timeout=120), other.finish(timeout=60)
        assert cut_last["done"] == other_last["done"] == "finished"
    finally:
        for trainer in trainers.values():
            if trainer.proc.poll() is None:
                trainer.proc.kill()
                trainer.proc.wait()
        teacher.send_signal(signal.SIGTERM)
        try:
            teacher.wait(timeout=15)
        except subprocess.TimeoutExpired:
            teacher.kill()
            teacher.wait()
        log.close()

    during = [e for e, t in cut.epochs() if cut_at + 1 < t < restored_at]
    assert len(during) <= 1, f"the cut link still carried reports: {during}"
    after = [t for _, t in cut.epochs() if t > restored_at]
    recovery = after[0] - restored_at
    other_during = [e for e, t in other.epochs() if cut_at < t < restored_at]

    final = build_teacher(settings)
    try:
        for host, run_id in runs.items():
            data = final.progression(run_id).model_dump(mode="json")
            points = [{k: v for k, v in p.items() if k != "recorded_at"} for p in data["points"]]
            evaluations = [
                {k: v for k, v in e.items() if k != "recorded_at"} for e in data["evaluations"]
            ]
            assert [p["epoch"] for p in points] == list(range(RUN["epoch_budget"])), host
            assert (points, evaluations) == expected, f"{host}: progression differs"
    finally:
        final.storage.close()
    print(
        f"\n[netns] link of {cut_host} cut at epoch >= {CUT_AT_EPOCH} for "
        f"{restored_at - cut_at:.1f} s; first report {recovery:.1f} s after restore; "
        f"{other_host} recorded {len(other_during)} epochs during the outage; "
        f"both runs complete, identical to the uninterrupted run; loop restarts on Zenoh "
        f"'Timeout' replies: {cut_last['restarts']} ({cut_host}), {other_last['restarts']}"
    )
