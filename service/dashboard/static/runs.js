// The runs page: every run as a row, filtered by status and labels, patched live.
"use strict";

(() => {
  const S = Safestep;
  const form = document.getElementById("filters");
  const body = document.querySelector("#runs tbody");
  let rows = new Map(); // run id -> row data, for live patching

  function filters() {
    const params = new URLSearchParams(location.search);
    return { status: params.get("status") || "", label: params.get("label") || "" };
  }

  function query({ status, label }) {
    const params = new URLSearchParams();
    if (status) params.set("status", status);
    for (const item of label.split(",").map((s) => s.trim()).filter(Boolean)) {
      params.append("label", item);
    }
    return params;
  }

  function actions(run) {
    const box = S.el("span", { class: "actions" });
    if (run.status === "created" || run.status === "stopped") {
      box.append(S.el("button", { class: "start", text: "Start", onclick: () => act(run.id, "start") }));
    }
    if (run.status === "created" || run.status === "running") {
      box.append(S.el("button", { class: "stop", text: "Stop", onclick: () => act(run.id, "stop") }));
    }
    return box;
  }

  async function act(runId, what) {
    try {
      await S.api(`/runs/${runId}/${what}`, { method: "POST" });
      refresh();
    } catch (error) {
      S.showError(error);
    }
  }

  function costClass(run) {
    return run.ma_cost !== null && run.ma_cost > run.cost_limit ? "num over" : "num";
  }

  function fillRow(tr, run) {
    const href = `/dashboard/runs/${encodeURIComponent(run.id)}`;
    const labels = Object.entries(run.labels).map(([k, v]) => S.el("span", { class: "chip", text: `${k}=${v}` }));
    tr.replaceChildren(
      S.el("td", { class: "run" }, S.el("a", { href, text: run.name || run.id }), S.el("div", { class: "muted small", text: run.id }), ...labels),
      S.el("td", {}, S.el("span", { class: `status ${run.status}`, text: run.status, title: run.status_reason })),
      S.el("td", { text: run.curriculum }),
      S.el("td", { text: run.policy }),
      S.el("td", { text: run.algorithm || "–" }),
      S.el("td", { class: "task", title: `task ${run.current_task} of 0..${run.target_task}: ${run.current_task_name}` },
        `${run.current_task} ${run.current_task_name} `, S.el("span", { class: "muted small", text: `→ ${run.target_task}` })),
      S.el("td", { class: "num epochs", text: `${run.epochs_done} / ${run.epoch_budget}` }),
      S.el("td", { class: "num ma-return", text: S.fmt(run.ma_return) }),
      S.el("td", { class: costClass(run) + " ma-cost", text: S.fmt(run.ma_cost) }),
      S.el("td", { class: "num regret", text: S.fmt(run.regret, 1) }),
      S.el("td", { class: "last-report", "data-at": run.last_report_at || "", text: S.ago(run.last_report_at) }),
      S.el("td", { class: "worker", title: run.heartbeat_at ? `last heartbeat ${S.ago(run.heartbeat_at)}` : "" },
        run.holder || "–", run.heartbeat_at ? S.el("div", { class: "muted small", text: S.ago(run.heartbeat_at) }) : ""),
      S.el("td", {}, actions(run)),
    );
  }

  function render(overview) {
    rows = new Map(overview.runs.map((run) => [run.id, run]));
    const fragment = document.createDocumentFragment();
    for (const run of overview.runs) {
      const tr = S.el("tr", { "data-run-id": run.id });
      fillRow(tr, run);
      fragment.append(tr);
    }
    body.replaceChildren(fragment);
    document.getElementById("count").textContent = `${overview.count} run(s)`;
    document.getElementById("empty").hidden = overview.count > 0;
    const values = document.getElementById("label-values");
    values.replaceChildren(
      ...Object.entries(overview.labels).flatMap(([k, vs]) => vs.map((v) => S.el("option", { value: `${k}=${v}` }))),
    );
  }

  const refresh = S.refresher(async () => {
    render(await S.api("/dashboard/api/runs?" + query(filters())));
  }, 1000);

  // An epoch event carries the row's new numbers: patch in place, no fetch.
  function onEvent(event) {
    const run = rows.get(event.run_id);
    if (event.kind !== "epoch" || !run) return refresh();
    const d = event.data;
    Object.assign(run, {
      epochs_done: event.epoch, ma_return: d.ma_return, ma_cost: d.ma_cost, regret: d.regret,
      current_task: d.next_task, last_report_at: event.at,
    });
    const tr = body.querySelector(`tr[data-run-id="${CSS.escape(run.id)}"]`);
    if (!tr) return refresh();
    if (d.next_task !== d.task_id) return refresh(); // the task name changes too
    tr.querySelector(".epochs").textContent = `${run.epochs_done} / ${run.epoch_budget}`;
    tr.querySelector(".ma-return").textContent = S.fmt(run.ma_return);
    const cost = tr.querySelector(".ma-cost");
    cost.textContent = S.fmt(run.ma_cost);
    cost.className = costClass(run) + " ma-cost";
    tr.querySelector(".regret").textContent = S.fmt(run.regret, 1);
    const last = tr.querySelector(".last-report");
    last.dataset.at = event.at;
    last.textContent = S.ago(event.at);
  }

  async function main() {
    const cfg = await S.header();
    const select = form.elements.status;
    for (const status of cfg.statuses) select.append(S.el("option", { value: status, text: status }));
    const current = filters();
    select.value = current.status;
    form.elements.label.value = current.label;
    const compare = new URLSearchParams(query(current));
    compare.delete("status");
    document.getElementById("compare-link").href = "/dashboard/compare?" + compare;
    form.addEventListener("submit", (event) => {
      event.preventDefault();
      const next = { status: select.value, label: form.elements.label.value };
      history.replaceState(null, "", "?" + new URLSearchParams(Object.entries(next).filter(([, v]) => v)));
      const link = query(next);
      link.delete("status");
      document.getElementById("compare-link").href = "/dashboard/compare?" + link;
      refresh();
    });
    refresh();
    S.live(null, onEvent, refresh);
    setInterval(() => {
      for (const cell of body.querySelectorAll(".last-report")) cell.textContent = S.ago(cell.dataset.at || null);
    }, 5000);
  }

  main().catch(S.showError);
})();
