"""The dashboard in a real headless Chromium (Debian's), against a real `safestep serve`.

A scripted trainer reports epochs over REST while the pages are open; screenshots of
every page land in artifacts/screenshots/ for a human to look at.
"""

import json
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from playwright.sync_api import Browser, Page, sync_playwright

from tests.conftest import ROOT, TeacherProcess
from tests.dashboard.conftest import CURRICULA
from trainer_client.loop import train_run
from trainer_client.rest import RestTeacher
from trainer_client.scripted import ScriptedLearner

CHROMIUM = Path("/usr/bin/chromium")
SHOTS = ROOT / "artifacts" / "screenshots"
TOKEN = "dash-test-token"


@pytest.fixture(scope="module")
def teacher(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TeacherProcess]:
    """A teacher with the layout curriculum and an API token (so the pages must send it)."""
    env = {"SAFESTEP_CURRICULA_DIR": str(CURRICULA), "SAFESTEP_API_TOKEN": TOKEN}
    process = TeacherProcess(tmp_path_factory.mktemp("dash") / "dash.db", env=env).start()
    yield process
    process.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    if not CHROMIUM.exists():  # CI on a fresh machine: the project's script installs it
        subprocess.run(["bash", str(ROOT / "scripts" / "install-browser.sh")], check=True)
    SHOTS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(
            executable_path=str(CHROMIUM),
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking"],
        )
        yield chromium
        chromium.close()


@pytest.fixture
def page(browser: Browser) -> Iterator[Page]:
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("requestfailed", lambda request: errors.append(f"failed: {request.url}"))
    yield page
    found = list(errors)
    context.close()
    assert not found, found


@pytest.fixture(scope="module")
def api(teacher: TeacherProcess) -> Iterator[httpx.Client]:
    headers = {"Authorization": f"Bearer {TOKEN}"}
    with httpx.Client(base_url=teacher.url, headers=headers, timeout=10) as client:
        yield client


@pytest.fixture(scope="module")
def trainer(teacher: TeacherProcess) -> Iterator[RestTeacher]:
    client = RestTeacher(teacher.url, token=TOKEN)
    yield client
    client.close()


def started(api: httpx.Client, **spec: Any) -> str:
    response = api.post("/runs", json={"curriculum": "dashdemo", **spec})
    assert response.status_code == 201, response.text
    run_id = response.json()["id"]
    assert api.post(f"/runs/{run_id}/start").status_code == 200
    return run_id


def train(trainer: RestTeacher, run_id: str, epochs: int, seed: int = 0) -> None:
    """Scripted epochs over REST; a fresh learner per call is fine for these tests."""
    train_run(trainer, run_id, ScriptedLearner(seed), max_epochs=epochs)


def points(page: Page, chart: str) -> int:
    return int(page.get_attribute(f"#{chart}", "data-points") or -1)


def shot(page: Page, name: str) -> None:
    page.screenshot(path=str(SHOTS / f"{name}.png"), full_page=True)


def record(name: str, value: float) -> None:
    """Keep measured figures beside the screenshots."""
    path = SHOTS / "measurements.json"
    figures = json.loads(path.read_text()) if path.exists() else {}
    figures[name] = round(value, 4)
    path.write_text(json.dumps(figures, indent=2))


def test_runs_page_lists_runs_filters_and_updates_live(
    page: Page, api: httpx.Client, trainer: RestTeacher, teacher: TeacherProcess
) -> None:
    ours = started(api, name="runs-page", labels={"algo": "PPOLag", "suite": "runs"})
    other = started(api, name="other", policy={"kind": "baseline"}, labels={"suite": "else"})
    train(trainer, ours, 12)
    page.goto(teacher.url + "/")
    row = page.locator(f'tr[data-run-id="{ours}"]')
    row.wait_for()
    assert row.locator(".epochs").inner_text().startswith("12 /")
    assert "PPOLag" in row.inner_text() and "adaptive" in row.inner_text()
    assert page.locator(f'tr[data-run-id="{other}"]').count() == 1
    train(trainer, ours, 2)  # live: the row changes without a reload
    page.wait_for_function(
        f"""document.querySelector('tr[data-run-id="{ours}"] .epochs')
            .textContent.startsWith('14 /')""",
        timeout=3000,
    )
    shot(page, "runs-page")
    page.fill("input[name=label]", "suite=runs")
    page.click("#filters button[type=submit]")
    page.wait_for_function(f"!document.querySelector('tr[data-run-id=\"{other}\"]')")
    assert page.locator("tbody tr").count() == 1
    shot(page, "runs-page-filtered")


def test_run_page_charts_live_update_swap_and_stop(
    page: Page, api: httpx.Client, trainer: RestTeacher, teacher: TeacherProcess
) -> None:
    run_id = started(
        api,
        name="run-page",
        policy={"kind": "adaptive", "kappa": 3},
        labels={"algo": "PPOLag"},
        epoch_budget=200,
    )
    train(trainer, run_id, 25)
    page.goto(f"{teacher.url}/dashboard/runs/{run_id}")
    page.wait_for_function("document.querySelector('#chart-task').dataset.points === '25'")
    for chart in ("chart-task", "chart-return", "chart-cost", "chart-regret"):
        assert points(page, chart) == 25, chart
    assert points(page, "chart-eval-return") == 2  # evaluations after epochs 9 and 19
    assert page.locator("#chart-task .main-svg").count() > 0  # Plotly drew it
    changes = api.get(f"/dashboard/api/runs/{run_id}").json()["task_changes"]
    assert changes, "the scripted learner advances with kappa = 3"
    # grey lines at task changes, and the dashed cost limit on the cost chart
    assert page.locator("#chart-return .shapelayer path").count() == len(changes)
    assert page.locator("#chart-cost .shapelayer path").count() == len(changes) + 1
    images = page.locator(".task-card img")
    assert images.count() == 4
    page.wait_for_function(
        "[...document.querySelectorAll('.task-card img')].every(i => i.complete && i.naturalWidth)"
    )
    assert "successful epochs" in page.inner_text("#competence-summary")
    shot(page, "run-page")

    page.evaluate("window.__notReloaded = true")
    started_at = time.perf_counter()
    train(trainer, run_id, 1)
    page.wait_for_function(
        "document.querySelector('#chart-task').dataset.points === '26'", timeout=2000
    )
    record("event_to_screen_seconds", time.perf_counter() - started_at)
    assert page.evaluate("window.__notReloaded") is True
    assert page.inner_text('[data-fact="Epochs"]').startswith("26 /")

    # mutations need the token: without it the page shows the teacher's refusal
    page.select_option("#swap-form select", "static")
    page.click("#swap-form button")
    page.locator("#error").wait_for()
    assert "401" in page.inner_text("#error")
    page.fill("#token-box input", TOKEN)
    page.click("#swap-form button")
    page.wait_for_function("document.querySelector('#policy-spec').textContent.includes('static')")
    assert api.get(f"/runs/{run_id}").json()["spec"]["policy"]["kind"] == "static"

    page.click("#stop-button")
    page.wait_for_function("document.querySelector('#run-status').textContent === 'stopped'")
    assert api.get(f"/runs/{run_id}").json()["status"] == "stopped"
    assert trainer.assignment(run_id).stop
    shot(page, "run-page-stopped")


def test_compare_page_shows_bands_for_groups_of_three_seeds(
    page: Page, api: httpx.Client, trainer: RestTeacher, teacher: TeacherProcess
) -> None:
    groups = {
        "baseline": {"kind": "baseline"},
        "static": {"kind": "static", "switch_epochs": [8, 16, 24]},
        "adaptive": {"kind": "adaptive", "kappa": 4},
    }
    for group, policy in groups.items():
        for seed in range(3):
            run_id = started(
                api,
                name=f"{group}-{seed}",
                seed=seed,
                policy=policy,
                labels={"suite": "compare", "group": group},
            )
            train(trainer, run_id, 36, seed=seed)
    page.goto(f"{teacher.url}/dashboard/compare?group_by=label:group&label=suite=compare")
    page.wait_for_function("document.querySelectorAll('#final-table tbody tr').length === 3")
    traces = page.evaluate(
        """() => document.getElementById('chart-return').data
              .map(t => ({name: t.name, meta: t.meta, n: t.x.length}))"""
    )
    bands = [t for t in traces if t["meta"] == "band"]
    assert len(bands) == 3 and all(t["n"] == 2 * 36 for t in bands), traces
    assert page.locator("#chart-return .scatterlayer .js-fill").count() == 3
    seeds = page.evaluate("document.getElementById('chart-progression').data.length")
    assert seeds == 9
    static_row = page.locator('#final-table tr[data-group="static"]')
    assert static_row.locator("td").nth(1).inner_text() == "3"
    # the static schedule is shared by all three seeds: its changes are drawn as grey lines
    assert page.locator("#chart-return .shapelayer path").count() >= 3
    shot(page, "compare-page")
