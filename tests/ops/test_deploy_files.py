"""deploy/: what can be checked on one machine without a cluster, checked for real.

- the systemd unit passes `systemd-analyze verify` (with the install paths pointed here);
- the environment file, the Kubernetes Deployment and the compose service each give the
  teacher valid settings (that would start: exposure needs the token they set);
- the Kubernetes manifests validate against the Kubernetes 1.37 schemas
  (kubernetes-validate, strict), the compose file against the Compose Specification
  schema (check-jsonschema's vendored copy);
- the Slurm job is valid bash and hands its array task's run id and a TLS endpoint to
  `safestep train` (run with a stand-in `safestep`);
- the zenohd router configuration loads with the Zenoh library (the same configuration
  parser as zenohd) and, run as a router with certificates from gen-certs.sh, carries a
  real teacher and a scripted trainer over mTLS while its access control turns away an
  unknown certificate, a client without one, plain TCP, and a trainer impersonating the
  teacher.
"""

import json
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import yaml
import zenoh

from schemas.zenoh import run_key, session_config
from service.settings import Settings
from tests.conftest import ROOT, TeacherProcess, free_port
from trainer_client.loop import train_run
from trainer_client.retry import RetryPolicy
from trainer_client.scripted import ScriptedLearner
from trainer_client.zenoh_client import ZenohTeacher

DEPLOY = ROOT / "deploy"
BIN = Path(sys.executable).parent


def settings_from(env: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> Settings:
    """The teacher's settings as `safestep serve` would build them from `env`."""
    for key in [k for k in os.environ if k.startswith("SAFESTEP_")]:
        monkeypatch.delenv(key)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    settings = Settings()
    settings.check_exposure()
    return settings


def assert_fleet_client(settings: Settings) -> None:
    assert settings.zenoh_mode == "client" and settings.zenoh_listen == []
    assert settings.zenoh_connect and all(
        e.startswith("tls/") and "enable_mtls=true" in e for e in settings.zenoh_connect
    )
    assert settings.api_token and settings.host == "0.0.0.0"


# -- systemd -------------------------------------------------------------------------


def test_systemd_unit_verifies(tmp_path: Path) -> None:
    if shutil.which("systemd-analyze") is None:
        pytest.skip("systemd-analyze is not installed here")
    unit = (DEPLOY / "systemd" / "safestep-teacher.service").read_text()
    unit = unit.replace("/opt/safestep/.venv/bin/safestep", str(BIN / "safestep"))
    unit = unit.replace("/etc/safestep/teacher.env", str(DEPLOY / "systemd/safestep-teacher.env"))
    (tmp_path / "safestep-teacher.service").write_text(unit)
    result = subprocess.run(
        ["systemd-analyze", "verify", str(tmp_path / "safestep-teacher.service")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "safestep-teacher.service" not in result.stderr, result.stderr


def test_environment_file_gives_valid_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    path = DEPLOY / "systemd" / "safestep-teacher.env"
    dumped = subprocess.run(
        ["bash", "-c", f'set -a; . "{path}"; env -0'], capture_output=True, timeout=30, check=True
    ).stdout.decode()
    env = dict(item.split("=", 1) for item in dumped.split("\0") if item.startswith("SAFESTEP_"))
    settings = settings_from(env, monkeypatch)
    assert_fleet_client(settings)
    assert settings.database_url.startswith("postgresql://")
    assert len(settings.zenoh_connect) == 2


# -- Kubernetes and compose ----------------------------------------------------------


def test_kubernetes_manifests_validate(monkeypatch: pytest.MonkeyPatch) -> None:
    files = sorted(
        str(p) for p in (DEPLOY / "k8s").glob("*.yaml") if p.name != "kustomization.yaml"
    )
    result = subprocess.run(
        [str(BIN / "kubernetes-validate"), "--strict", "--quiet", *files],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    kustomization = yaml.safe_load((DEPLOY / "k8s" / "kustomization.yaml").read_text())
    assert sorted(kustomization["resources"]) == sorted(Path(f).name for f in files)

    docs = list(yaml.safe_load_all((DEPLOY / "k8s" / "teacher.yaml").read_text()))
    (deployment,) = [d for d in docs if d["kind"] == "Deployment"]
    (container,) = deployment["spec"]["template"]["spec"]["containers"]
    env = {e["name"]: e.get("value", "from-secret") for e in container["env"]}
    env["SAFESTEP_DATABASE_URL"] = "postgresql://u:p@postgres/safestep"
    assert_fleet_client(settings_from(env, monkeypatch))
    assert container["readinessProbe"]["httpGet"]["path"] == "/health"


def test_compose_file_validates(monkeypatch: pytest.MonkeyPatch) -> None:
    result = subprocess.run(
        [
            str(BIN / "check-jsonschema"),
            "--builtin-schema",
            "vendor.compose-spec",
            str(DEPLOY / "compose.yaml"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    compose = yaml.safe_load((DEPLOY / "compose.yaml").read_text())
    env = {
        k: v.replace("${POSTGRES_PASSWORD}", "pw")
        for k, v in compose["services"]["teacher"]["environment"].items()
    }
    env["SAFESTEP_API_TOKEN"] = "token"
    assert_fleet_client(settings_from(env, monkeypatch))
    assert compose["services"]["teacher"]["ports"] == ["127.0.0.1:8000:8000"]


# -- Slurm ---------------------------------------------------------------------------


def test_slurm_job_trains_its_array_tasks_run(tmp_path: Path) -> None:
    job = DEPLOY / "slurm" / "trainers.sbatch"
    subprocess.run(["bash", "-n", str(job)], check=True, timeout=30)
    directives = [line for line in job.read_text().splitlines() if line.startswith("#SBATCH")]
    assert any("--requeue" in line for line in directives)
    stand_in = tmp_path / "safestep"
    stand_in.write_text('#!/bin/bash\nprintf "%s\\n" "$@" > "$ARGS_OUT"\n')
    stand_in.chmod(0o755)
    (tmp_path / "runs.txt").write_text("run-a\nrun-b\nrun-c\n")
    env = {
        "PATH": os.environ["PATH"],
        "HOME": str(tmp_path),
        "SAFESTEP": str(stand_in),
        "ARGS_OUT": str(tmp_path / "args"),
        "RUNS_FILE": str(tmp_path / "runs.txt"),
        "ROUTER": "zenoh-router-1.example.org:7447",
        "SLURM_ARRAY_TASK_ID": "1",
    }
    subprocess.run(["bash", str(job)], env=env, check=True, timeout=30)
    args = (tmp_path / "args").read_text().splitlines()
    assert args[:3] == ["train", "--run", "run-b"]
    endpoint = args[args.index("--teacher") + 1]
    assert endpoint.startswith("tls/zenoh-router-1.example.org:7447#root_ca_certificate_file=")
    assert endpoint.endswith("enable_mtls=true")


# -- the Zenoh router: TLS and access control ----------------------------------------


@pytest.fixture(scope="module")
def certs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("tls")
    subprocess.run(
        ["bash", str(DEPLOY / "zenoh" / "gen-certs.sh"), str(out), "localhost", "127.0.0.1"],
        check=True,
        capture_output=True,
        timeout=60,
    )
    # An identity the CA signed but the access control does not name.
    subj = ["-subj", "/CN=safestep-intruder"]
    run = ["openssl"]
    subprocess.run(
        [
            *run,
            "ecparam",
            "-name",
            "prime256v1",
            "-genkey",
            "-noout",
            "-out",
            str(out / "intruder.key"),
        ],
        check=True,
        timeout=30,
    )
    subprocess.run(
        [
            *run,
            "req",
            "-new",
            "-key",
            str(out / "intruder.key"),
            *subj,
            "-out",
            str(out / "intruder.csr"),
        ],
        check=True,
        timeout=30,
    )
    (out / "intruder.ext").write_text("extendedKeyUsage=clientAuth\n")
    subprocess.run(
        [
            *run,
            "x509",
            "-req",
            "-in",
            str(out / "intruder.csr"),
            "-CA",
            str(out / "ca.pem"),
            "-CAkey",
            str(out / "ca.key"),
            "-CAcreateserial",
            "-days",
            "2",
            "-extfile",
            str(out / "intruder.ext"),
            "-out",
            str(out / "intruder.pem"),
        ],
        check=True,
        capture_output=True,
        timeout=30,
    )
    return out


def endpoint(port: int, certs: Path, who: str | None) -> str:
    config = f"root_ca_certificate_file={certs / 'ca.pem'}"
    if who is not None:
        config += (
            f";connect_certificate_file={certs / who}.pem"
            f";connect_private_key_file={certs / who}.key;enable_mtls=true"
        )
    return f"tls/localhost:{port}#{config}"


@pytest.fixture(scope="module")
def router(certs: Path) -> Iterator[int]:
    """deploy/zenoh/router.json5 as it is, with this machine's paths and port."""
    config = zenoh.Config.from_file(str(DEPLOY / "zenoh" / "router.json5"))
    for key, name in [
        ("root_ca_certificate", "ca.pem"),
        ("listen_certificate", "router.pem"),
        ("listen_private_key", "router.key"),
        ("connect_certificate", "router.pem"),
        ("connect_private_key", "router.key"),
    ]:
        config.insert_json5(f"transport/link/tls/{key}", json.dumps(str(certs / name)))
    port = free_port()
    config.insert_json5("listen/endpoints", json.dumps([f"tls/127.0.0.1:{port}"]))
    with zenoh.open(config):
        yield port


def test_router_carries_teacher_and_trainer_over_mtls_and_refuses_others(
    router: int, certs: Path, tmp_path: Path
) -> None:
    env = {
        "SAFESTEP_ZENOH_ENABLED": "true",
        "SAFESTEP_ZENOH_MODE": "client",
        "SAFESTEP_ZENOH_LISTEN": "[]",
        "SAFESTEP_ZENOH_CONNECT": json.dumps([endpoint(router, certs, "teacher")]),
    }
    with TeacherProcess(tmp_path / "teacher.db", env=env, zenoh=False) as teacher:
        assert httpx.get(teacher.url + "/health").json()["zenoh"] == "ok"
        spec = {
            "epoch_budget": 12,
            "eval_every": 4,
            "eval_episodes": 1,
            "policy": {"kind": "adaptive", "kappa": 2},
        }
        run_id = httpx.post(teacher.url + "/runs", json=spec).json()["id"]
        httpx.post(f"{teacher.url}/runs/{run_id}/start").raise_for_status()

        # A trainer's session may also declare a queryable on the teacher's keys: the
        # router must not route anyone's queries to it.
        impostor = zenoh.open(
            session_config("client", connect=[endpoint(router, certs, "trainer")])
        )
        fake = impostor.declare_queryable(
            run_key("*", "report"), lambda q: q.reply(q.key_expr, b'{"fake": true}')
        )
        with ZenohTeacher(endpoint(router, certs, "trainer"), retry=RetryPolicy(attempts=20)) as t:
            last = train_run(t, run_id, ScriptedLearner(seed=1))
        assert last.status == "finished"
        points = httpx.get(f"{teacher.url}/runs/{run_id}/progression").json()["points"]
        assert [p["epoch"] for p in points] == list(range(12))

        with zenoh.open(
            session_config("client", connect=[endpoint(router, certs, "intruder")])
        ) as intruder:
            time.sleep(0.3)
            assert list(intruder.get(run_key(run_id, "info"), timeout=2)) == []
        fake.undeclare()
        impostor.close()
    for refused in (endpoint(router, certs, None), f"tcp/127.0.0.1:{router}"):
        with pytest.raises(zenoh.ZError):
            zenoh.open(session_config("client", connect=[refused]))
