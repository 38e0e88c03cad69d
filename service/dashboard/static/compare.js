// The compare page: groups of runs (e.g. baseline vs static vs adaptive, several seeds each).
"use strict";

(() => {
  const S = Safestep;
  const form = document.getElementById("controls");
  let known = new Set();

  function params() {
    const p = new URLSearchParams(location.search);
    return { group_by: p.get("group_by") || "policy", label: p.getAll("label").join(", ") };
  }

  function query({ group_by, label }) {
    const p = new URLSearchParams({ group_by });
    for (const item of label.split(",").map((s) => s.trim()).filter(Boolean)) p.append("label", item);
    return p;
  }

  // Mean line plus a standard-error band (a closed polygon over the epochs with an error).
  function bandTraces(group, band, color) {
    const xs = [];
    const upper = [];
    const lower = [];
    group.epochs.forEach((x, i) => {
      if (band.stderr[i] !== null && band.mean[i] !== null) {
        xs.push(x);
        upper.push(band.mean[i] + band.stderr[i]);
        lower.push(band.mean[i] - band.stderr[i]);
      }
    });
    return [
      {
        x: [...xs, ...xs.slice().reverse()], y: [...upper, ...lower.reverse()], type: "scatter",
        mode: "lines", fill: "toself", fillcolor: S.rgba(color, 0.2), line: { width: 0 },
        hoverinfo: "skip", legendgroup: group.key, showlegend: false, name: `${group.key} ± SE`,
        meta: "band",
      },
      {
        x: group.epochs, y: band.mean, type: "scatter", mode: "lines", line: { color, width: 1.8 },
        name: `${group.key} (n=${group.run_ids.length})`, legendgroup: group.key, meta: "mean",
      },
    ];
  }

  function render(view) {
    known = new Set(view.groups.flatMap((g) => g.run_ids));
    const color = (i) => S.COLORS[i % S.COLORS.length];
    const lines = S.changeLines([...new Set(view.groups.flatMap((g) => g.task_changes))]);
    const legend = { showlegend: true, legend: { orientation: "h", y: -0.25, font: { size: 11 } }, height: 290 };
    const chart = (id, title, metric, extraShapes = []) => S.plot(
      id, view.groups.flatMap((g, i) => bandTraces(g, g[metric], color(i))),
      S.layout(title, { ...legend, shapes: [...lines, ...extraShapes] }),
    );
    chart("chart-return", "MA-100 return", "ma_return");
    chart("chart-cost", "MA-100 cost", "ma_cost", view.cost_limit === null ? [] : [S.limitLine(view.cost_limit)]);
    chart("chart-regret", "Cumulative regret", "regret");
    const seeds = view.groups.flatMap((g, i) => g.progressions.map((p, j) => ({
      x: p.epochs, y: p.task, type: "scatter", mode: "lines", opacity: 0.35,
      line: { shape: "hv", color: color(i), width: 3 }, name: g.key, legendgroup: g.key,
      showlegend: j === 0, hovertemplate: `${g.key} seed ${p.seed}: task %{y} at epoch %{x}<extra></extra>`,
    })));
    S.plot("chart-progression", seeds, S.layout("Task progression per seed", { ...legend, yaxis: { dtick: 1, title: { text: "task" } } }));
    const cell = (f, digits = 2) => S.el("td", {
      class: "num", text: f.mean === null ? "–" : `${S.fmt(f.mean, digits)} ± ${S.fmt(f.stderr ?? 0, digits)}`,
    });
    document.querySelector("#final-table tbody").replaceChildren(...view.groups.map((g, i) => S.el(
      "tr", { "data-group": g.key },
      S.el("td", {}, S.el("span", { class: "swatch", style: `background:${color(i)}` }), g.key),
      S.el("td", { class: "num", text: String(g.run_ids.length) }),
      cell(g.final_return), cell(g.final_cost), cell(g.final_regret, 1),
      cell(g.final_eval_return), cell(g.final_eval_cost),
    )));
    document.getElementById("group-count").textContent =
      `${view.groups.length} group(s), ${known.size} run(s), up to ${view.total_points} epochs`;
  }

  const refresh = S.refresher(async () => {
    render(await S.api("/dashboard/api/compare?" + query(params())));
  }, 2000);

  async function main() {
    await S.header();
    const overview = await S.api("/dashboard/api/runs");
    const select = form.elements.group_by;
    for (const key of Object.keys(overview.labels)) {
      select.append(S.el("option", { value: `label:${key}`, text: `label ${key}` }));
    }
    const current = params();
    select.value = current.group_by;
    form.elements.label.value = current.label;
    form.addEventListener("submit", (event) => {
      event.preventDefault();
      history.replaceState(null, "", "?" + query({ group_by: select.value, label: form.elements.label.value }));
      refresh();
    });
    refresh();
    S.live(null, (event) => {
      if (known.has(event.run_id) || event.kind === "created") refresh();
    }, refresh);
  }

  main().catch(S.showError);
})();
