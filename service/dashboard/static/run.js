// The run page: progression, training and evaluation curves, competence, tasks, policy.
"use strict";

(() => {
  const S = Safestep;
  const runId = decodeURIComponent(location.pathname.split("/").filter(Boolean).pop());
  let view = null;
  let tasksKey = "";
  let cfg = null;

  function facts(run, costLimit) {
    const items = [
      ["Curriculum", `${run.spec.curriculum} (target task ${run.target_task})`],
      ["Policy", run.spec.policy.kind],
      ["Algorithm", run.spec.labels.algo || "–"],
      ["Seed", String(run.spec.seed)],
      ["Task", `${run.current_task} ${run.curriculum_tasks[run.current_task] || ""}`],
      ["Epochs", `${run.next_epoch} / ${run.spec.epoch_budget}`],
      ["MA return", S.fmt(run.ma_return)],
      ["MA cost", `${S.fmt(run.ma_cost)} (limit ${S.fmt(costLimit, 1)})`],
      ["Regret", S.fmt(run.regret, 1)],
      ["Episodes", String(run.episodes)],
      ["Last report", S.ago(run.last_report_at)],
      ["Labels", Object.entries(run.spec.labels).map(([k, v]) => `${k}=${v}`).join(", ") || "–"],
    ];
    return items.flatMap(([k, v]) => [S.el("dt", { text: k }), S.el("dd", { text: v, "data-fact": k })]);
  }

  function renderSummary(v) {
    const run = v.run;
    document.title = `safestep · ${run.name || run.id}`;
    document.getElementById("run-name").textContent = run.name || run.id;
    const status = document.getElementById("run-status");
    status.textContent = run.status;
    status.className = `status ${run.status}`;
    document.getElementById("run-reason").textContent = run.status_reason;
    document.getElementById("run-facts").replaceChildren(...facts(run, v.cost_limit));
    const box = document.getElementById("run-actions");
    const buttons = [];
    if (run.status === "created" || run.status === "stopped") {
      buttons.push(S.el("button", { id: "start-button", class: "start", text: "Start", onclick: () => act("start") }));
    }
    if (run.status === "created" || run.status === "running") {
      buttons.push(S.el("button", { id: "stop-button", class: "stop", text: "Stop", onclick: () => act("stop") }));
    }
    box.replaceChildren(...buttons);
  }

  async function act(what) {
    try {
      await S.api(`/runs/${runId}/${what}`, { method: "POST" });
      refresh();
    } catch (error) {
      S.showError(error);
    }
  }

  function renderCharts(v) {
    const s = v.series;
    const lines = v.task_changes_truncated ? [] : S.changeLines(v.task_changes.map((c) => c.epoch));
    const names = v.run.curriculum_tasks;
    const tickvals = names.map((_, i) => i);
    S.plot("chart-task", [{
      x: s.epochs, y: s.task, type: "scatter", mode: "lines", line: { shape: "hv", color: "#364fc7", width: 2 },
      text: s.task.map((t) => names[t]), hovertemplate: "epoch %{x}: task %{y} %{text}<extra></extra>",
    }], S.layout("Task progression", {
      yaxis: { tickvals, range: [-0.3, names.length - 0.7], title: { text: "task", font: { size: 11 } } },
      shapes: lines,
    }));
    const curve = (y, color, name) => ({
      x: s.epochs, y, type: "scatter", mode: "lines", name, line: { color, width: 1.6 },
      hovertemplate: `epoch %{x}: %{y:.3f}<extra>${name}</extra>`,
    });
    S.plot("chart-return", [curve(s.ma_return, "#2b8a3e", "MA return")], S.layout("MA-100 return", { shapes: lines }));
    S.plot("chart-cost", [curve(s.ma_cost, "#e8590c", "MA cost")],
      S.layout("MA-100 cost", { shapes: [...lines, S.limitLine(v.cost_limit)] }));
    S.plot("chart-regret", [curve(s.regret, "#862e9c", "regret")], S.layout("Cumulative regret", { shapes: lines }));
    const e = v.evaluations;
    const span = { range: [0, Math.max(1, s.epochs.length ? s.epochs[s.epochs.length - 1] : 1)] };
    const marks = (y, color, name) => ({
      x: e.epochs, y, type: "scatter", mode: e.epochs.length > 60 ? "lines" : "lines+markers", name,
      marker: { size: 4 }, line: { color, width: 1.2 },
    });
    S.plot("chart-eval-return", [marks(e.mean_return, "#2b8a3e", "eval return")],
      S.layout("Evaluation return", { shapes: lines, xaxis: span }));
    S.plot("chart-eval-cost", [marks(e.mean_cost, "#e8590c", "eval cost")],
      S.layout("Evaluation cost", { shapes: [...lines, S.limitLine(v.cost_limit)], xaxis: span }));
    const thinned = s.epochs.length < s.total_points;
    document.getElementById("downsampled").textContent = thinned
      ? `${s.total_points} epochs, drawn with ${s.epochs.length} points (min/max of the MA cost per bucket; task changes exact).`
      : `${s.total_points} epochs.`;
  }

  function renderCompetence(v) {
    const c = v.competence;
    const summary = document.getElementById("competence-summary");
    const bar = document.getElementById("competence-progress");
    if (!c) {
      summary.textContent = "No epoch reported yet.";
      bar.hidden = true;
      return;
    }
    summary.textContent = `${c.policy}: ${c.summary}`;
    if (c.successes !== null && c.needed) {
      bar.hidden = false;
      bar.firstElementChild.style.width = `${Math.min(100, (100 * c.successes) / c.needed)}%`;
      bar.title = `${c.successes} / ${c.needed}`;
      bar.dataset.label = `${c.successes} / ${c.needed} successful epochs`;
    } else {
      bar.hidden = true;
    }
    document.getElementById("competence-state").textContent = JSON.stringify(c.state, null, 2);
    const names = v.run.curriculum_tasks;
    S.plot("chart-distribution", [{
      x: names.map((_, i) => i), y: c.distribution, type: "bar",
      marker: { color: names.map((_, i) => (i === c.task_id ? "#364fc7" : "#adb5bd")) },
      text: names, hovertemplate: "task %{x} %{text}: %{y:.2f}<extra></extra>",
    }], S.layout("Task distribution of the next epoch", {
      height: 200, xaxis: { title: { text: "task" }, dtick: 1 }, yaxis: { range: [0, 1.05] },
    }));
  }

  function renderTasks(v) {
    const key = JSON.stringify(v.tasks);
    if (key !== tasksKey) {
      tasksKey = key;
      document.getElementById("tasks").replaceChildren(...v.tasks.map((t) => S.el(
        "figure", { class: "task-card", "data-task": String(t.id) },
        t.picture ? S.el("img", { src: t.picture, alt: `task ${t.id}`, width: 220, height: 220 }) : S.el("div", { class: "no-layout", text: "no layout" }),
        S.el("figcaption", {}, S.el("b", { text: `Task ${t.id}${t.is_target ? " (target)" : ""}` }),
          S.el("span", { text: ` ${t.name} · ${t.hazards} hazard(s)` }),
          t.description ? S.el("div", { class: "muted small", text: t.description }) : null),
      )));
    }
    for (const card of document.querySelectorAll(".task-card")) {
      card.classList.toggle("current", Number(card.dataset.task) === v.run.current_task);
    }
  }

  function renderPolicy(v) {
    document.getElementById("policy-spec").textContent = JSON.stringify(v.run.spec.policy, null, 2);
    const form = document.getElementById("swap-form");
    const finished = v.run.status === "finished" || v.run.status === "failed";
    for (const field of form.elements) field.disabled = finished;
  }

  function render(v) {
    view = v;
    renderSummary(v);
    renderCharts(v);
    renderCompetence(v);
    renderTasks(v);
    renderPolicy(v);
  }

  const refresh = S.refresher(async () => {
    render(await S.api(`/dashboard/api/runs/${encodeURIComponent(runId)}`));
  }, 1000);

  function setupSwap() {
    const form = document.getElementById("swap-form");
    const select = form.elements.kind;
    for (const kind of cfg.policy_kinds) select.append(S.el("option", { value: kind, text: kind }));
    const fill = () => (form.elements.spec.value = JSON.stringify(cfg.policy_defaults[select.value], null, 2));
    select.addEventListener("change", fill);
    fill();
    form.addEventListener("submit", async (event) => {
      event.preventDefault();
      const result = document.getElementById("swap-result");
      try {
        const spec = JSON.parse(form.elements.spec.value);
        await S.api(`/runs/${runId}/policy`, { method: "PATCH", body: spec });
        result.textContent = `swapped to ${spec.kind}`;
        refresh();
      } catch (error) {
        result.textContent = "";
        S.showError(error);
      }
    });
  }

  async function main() {
    cfg = await S.header();
    setupSwap();
    refresh();
    S.live([runId], refresh, refresh);
    setInterval(() => {
      const cell = document.querySelector('[data-fact="Last report"]');
      if (cell && view) cell.textContent = S.ago(view.run.last_report_at);
    }, 5000);
  }

  main().catch(S.showError);
})();
