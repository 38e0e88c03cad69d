// Shared by the three pages: API calls (with the token), live events, formatting, charts.
"use strict";

const Safestep = (() => {
  const TOKEN_KEY = "safestep.token";
  // Event kinds that change what the pages show (others, e.g. lease heartbeats, are ignored).
  const SHOWN = new Set(["created", "status", "task", "policy", "epoch", "evaluation", "deleted"]);
  const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"];
  let config = null;

  const token = () => localStorage.getItem(TOKEN_KEY) || "";

  // fetch JSON; mutating calls carry the API token when the user entered one.
  async function api(path, { method = "GET", body } = {}) {
    const headers = {};
    if (body !== undefined) headers["content-type"] = "application/json";
    if (method !== "GET" && token()) headers.authorization = "Bearer " + token();
    const response = await fetch(path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    const text = await response.text();
    const data = text ? JSON.parse(text) : null;
    if (!response.ok) {
      const detail = data && data.detail ? data.detail : text;
      throw new Error(`${response.status}: ${detail}`);
    }
    if (method !== "GET") clearError();
    return data;
  }

  async function getConfig() {
    if (!config) config = await api("/dashboard/api/config");
    return config;
  }

  // The header: navigation state, the live indicator, and the token field when needed.
  async function header() {
    const cfg = await getConfig();
    const box = document.getElementById("token-box");
    if (cfg.token_required && box) {
      box.hidden = false;
      const input = box.querySelector("input");
      input.value = token();
      input.addEventListener("input", () => localStorage.setItem(TOKEN_KEY, input.value.trim()));
    }
    return cfg;
  }

  function setLive(state) {
    const el = document.getElementById("live");
    if (!el) return;
    el.dataset.state = state;
    el.textContent = state === "live" ? "● live" : state === "polling" ? "◌ polling" : "○ connecting";
  }

  // Server-sent events for `runs` (all runs when null). While the stream stays down (no
  // EventSource, a proxy that refuses streams, the teacher away), `onResync` is polled every 5 s.
  function live(runs, onEvent, onResync) {
    const query = runs ? runs.map((id) => "run=" + encodeURIComponent(id)).join("&") : "";
    let source = null;
    let misses = 0; // the stream reconnects every few seconds: poll only if it stays down
    if (window.EventSource) {
      source = new EventSource("/dashboard/api/events" + (query ? "?" + query : ""));
      source.addEventListener("open", () => {
        misses = 0;
        setLive("live");
      });
      source.addEventListener("error", () => setLive("connecting"));
      source.addEventListener("run", (message) => {
        const event = JSON.parse(message.data);
        if (SHOWN.has(event.kind)) onEvent(event);
      });
      source.addEventListener("resync", () => onResync());
    }
    const poll = setInterval(() => {
      misses = source && source.readyState === EventSource.OPEN ? 0 : misses + 1;
      if (misses >= 2) {
        setLive("polling");
        onResync();
      }
    }, 5000);
    return {
      close() {
        clearInterval(poll);
        if (source) source.close();
      },
    };
  }

  // Run `fn` now, then at most once per `gap` ms, never twice at once; calls in between
  // coalesce into one trailing run, so a burst of epochs costs one fetch.
  function refresher(fn, gap) {
    let running = false;
    let queued = false;
    let timer = null;
    let last = -Infinity;
    async function go() {
      timer = null;
      if (running) {
        queued = true;
        return;
      }
      const wait = last + gap - performance.now();
      if (wait > 0) {
        timer = setTimeout(go, wait);
        return;
      }
      running = true;
      last = performance.now();
      try {
        await fn();
      } catch (error) {
        showError(error);
      }
      running = false;
      if (queued) {
        queued = false;
        go();
      }
    }
    return () => {
      if (!timer) go();
    };
  }

  function clearError() {
    const el = document.getElementById("error");
    if (el) el.hidden = true;
  }

  function showError(error) {
    const el = document.getElementById("error");
    if (!el) return console.error(error);
    el.textContent = String(error.message || error);
    el.hidden = false;
    clearTimeout(showError.timer);
    showError.timer = setTimeout(() => (el.hidden = true), 8000);
  }

  function fmt(value, digits = 2) {
    if (value === null || value === undefined) return "–";
    if (Math.abs(value) >= 1000) return value.toFixed(0);
    return value.toFixed(digits);
  }

  function ago(iso) {
    if (!iso) return "never";
    const seconds = Math.max(0, (Date.now() - Date.parse(iso)) / 1000);
    if (seconds < 60) return `${Math.round(seconds)} s ago`;
    if (seconds < 3600) return `${Math.round(seconds / 60)} min ago`;
    if (seconds < 86400) return `${Math.round(seconds / 3600)} h ago`;
    return new Date(iso).toLocaleString();
  }

  function el(tag, attrs = {}, ...children) {
    const node = document.createElement(tag);
    for (const [key, value] of Object.entries(attrs)) {
      if (key === "class") node.className = value;
      else if (key === "text") node.textContent = value;
      else if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
      else if (value !== null && value !== undefined && value !== false) node.setAttribute(key, value);
    }
    for (const child of children) if (child !== null && child !== undefined) node.append(child);
    return node;
  }

  // -- charts ------------------------------------------------------------------------

  // Grey vertical lines at task changes (the thesis' figures).
  function changeLines(epochs) {
    return epochs.map((x) => ({
      type: "line", xref: "x", yref: "paper", x0: x, x1: x, y0: 0, y1: 1,
      line: { color: "rgba(120,120,120,0.55)", width: 1 },
    }));
  }

  // The dashed cost-limit line.
  function limitLine(y) {
    return {
      type: "line", xref: "paper", yref: "y", x0: 0, x1: 1, y0: y, y1: y,
      line: { color: "#c92a2a", width: 1.5, dash: "dash" },
    };
  }

  // A compact chart layout; `extra` may override anything, axes are merged key by key.
  function layout(title, extra = {}) {
    const { xaxis = {}, yaxis = {}, ...rest } = extra;
    return {
      title: { text: title, font: { size: 14 }, x: 0.02 },
      height: 250,
      margin: { l: 50, r: 15, t: 34, b: 36 },
      xaxis: { title: { text: "epoch", font: { size: 11 } }, zeroline: false, ...xaxis },
      yaxis: { zeroline: false, ...yaxis },
      showlegend: false,
      hovermode: "x",
      paper_bgcolor: "#fff",
      plot_bgcolor: "#fff",
      ...rest,
    };
  }

  function plot(id, traces, chartLayout) {
    const node = document.getElementById(id);
    node.dataset.points = traces.length ? String(traces[0].x.length) : "0";
    return Plotly.react(node, traces, chartLayout, { displaylogo: false, responsive: true });
  }

  function rgba(hex, alpha) {
    const n = parseInt(hex.slice(1), 16);
    return `rgba(${(n >> 16) & 255},${(n >> 8) & 255},${n & 255},${alpha})`;
  }

  return {
    COLORS, api, getConfig, header, live, refresher, showError, clearError, fmt, ago, el,
    changeLines, limitLine, layout, plot, rgba, token,
  };
})();
