// A finished plan as the console shows it: summary, simulation verdict, waypoint
// table, elevation and slope profile, and two results side by side.

import { objectUrl } from "./api.js";

const num = (v, digits = 1) => (typeof v === "number" && Number.isFinite(v) ? v.toFixed(digits) : "–");

function node(tag, attrs = {}, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

/** The figures a result is judged by: [label, value] pairs. */
export function figures(result) {
  const p = result.path;
  const ps = result.path_stats;
  const sim = result.simulation;
  const rows = [
    ["Algorithm", result.stats.algorithm],
    ["Length", `${num(p.length_m)} m (3-D ${num(p.length_3d_m)} m)`],
    ["Cost", `${num(p.cost, 2)}${p.optimal ? " (optimal)" : ""}`],
    ["Energy", `${num(p.energy_wh, 2)} Wh`],
    ["Driving time", `${num(p.time_s)} s`],
    ["Max / mean slope", `${num(ps.max_slope_deg)}° / ${num(ps.mean_slope_deg)}°`],
    ["Climb / descent", `${num(ps.elevation_gain_m)} m / ${num(ps.elevation_loss_m)} m`],
    ["Expanded", `${result.stats.expanded.toLocaleString("en")} in ${num(result.stats.plan_ms)} ms`],
  ];
  if (sim) {
    rows.push(["Simulation", sim.verdict.feasible ? "feasible" : `not feasible (${sim.verdict.reasons.length} reasons)`]);
    rows.push(["Simulated", `${num(sim.metrics.duration_s)} s, ${num(sim.metrics.energy_wh, 2)} Wh`]);
  }
  return rows;
}

/** Fills the summary `<dl>`. */
export function renderSummary(dl, result) {
  dl.replaceChildren();
  for (const [k, v] of figures(result).filter(([k]) => !k.startsWith("Simul"))) {
    dl.append(node("dt", {}, k), node("dd", {}, v));
  }
}

/** The simulation verdict, or why there is none. */
export function renderVerdict(box, result) {
  box.replaceChildren();
  const sim = result && result.simulation;
  box.className = "verdict";
  if (!sim) {
    box.append(node("p", { class: "hint" }, "No simulation: tick “Simulate the rover on the path” and plan again."));
    return;
  }
  const v = sim.verdict;
  box.classList.add(v.feasible ? "ok" : "bad");
  const m = sim.metrics;
  const head = node("p", { class: "verdict-head", id: "verdict-text" });
  head.append(node("strong", {}, v.feasible ? "Feasible" : "Not feasible"));
  head.append(
    ` — the simulated rover ${m.reached_goal ? "reached" : "did not reach"} the goal in ${num(m.duration_s)} s, ` +
      `${num(m.energy_wh, 2)} Wh; max tilt ${num(m.max_tilt_deg)}°, tip-over margin ${num(m.min_tip_over_margin_deg)}°.`,
  );
  box.append(head);
  if (v.reasons.length) {
    const ul = node("ul", { class: "reasons" });
    for (const r of v.reasons.slice(0, 6)) {
      ul.append(node("li", {}, `${r.code} at s = ${num(r.s_m)} m: ${r.message}`));
    }
    if (v.reasons.length > 6) ul.append(node("li", {}, `and ${v.reasons.length - 6} more`));
    box.append(ul);
  }
}

/** One row per waypoint. */
export function renderTable(tbody, waypoints) {
  tbody.replaceChildren(
    ...waypoints.map((w, i) => {
      const tr = node("tr");
      tr.append(node("th", { scope: "row" }, String(i + 1)));
      for (const [v, d] of [[w.s_m, 1], [w.x, 1], [w.y, 1], [w.z, 2], [w.heading_deg, 0], [w.slope_deg, 1]]) {
        tr.append(node("td", {}, num(v, d)));
      }
      return tr;
    }),
  );
}

/** Elevation (dark, left axis) and slope (orange, right axis) against distance, with the limit dashed. */
export function drawProfile(canvas, waypoints, limit) {
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth || canvas.width;
  const h = canvas.clientHeight || canvas.height;
  canvas.width = Math.round(w * dpr);
  canvas.height = Math.round(h * dpr);
  const g = canvas.getContext("2d");
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  if (!waypoints || waypoints.length < 2) return;
  const css = getComputedStyle(canvas);
  const ink = css.getPropertyValue("--ink").trim() || "#222";
  const slopeInk = css.getPropertyValue("--slope").trim() || "#c25e00";
  const limitInk = css.getPropertyValue("--limit").trim() || "#b00020";
  const grid = css.getPropertyValue("--grid").trim() || "#ddd";
  const L = 42, R = 38, T = 8, B = 20;
  const pw = w - L - R, ph = h - T - B;
  const s1 = waypoints[waypoints.length - 1].s_m || 1;
  const zs = waypoints.map((p) => p.z);
  let z0 = Math.min(...zs), z1 = Math.max(...zs);
  if (z1 - z0 < 1) { z0 -= 0.5; z1 += 0.5; }
  const smax = Math.max(Number.isFinite(limit) ? limit : 0, ...waypoints.map((p) => p.slope_deg)) * 1.1 || 1;
  const X = (s) => L + (s / s1) * pw;
  const Yz = (z) => T + ph - ((z - z0) / (z1 - z0)) * ph;
  const Ys = (a) => T + ph - (a / smax) * ph;
  g.font = "11px system-ui, sans-serif";
  g.lineWidth = 1;
  g.strokeStyle = grid;
  g.fillStyle = ink;
  for (let i = 0; i <= 4; i++) {
    const y = T + (ph * i) / 4;
    g.beginPath(); g.moveTo(L, y); g.lineTo(L + pw, y); g.stroke();
  }
  g.textAlign = "right";
  g.fillText(num(z1), L - 4, T + 9);
  g.fillText(num(z0), L - 4, T + ph);
  g.textAlign = "left";
  g.fillStyle = slopeInk;
  g.fillText(`${num(smax, 0)}°`, L + pw + 4, T + 9);
  g.fillText("0°", L + pw + 4, T + ph);
  g.fillStyle = ink;
  g.textAlign = "center";
  g.fillText(`distance along the path, m (0 – ${num(s1, 0)})`, L + pw / 2, h - 5);
  g.textAlign = "left";
  if (Number.isFinite(limit)) {
    g.strokeStyle = limitInk;
    g.setLineDash([5, 4]);
    g.beginPath(); g.moveTo(L, Ys(limit)); g.lineTo(L + pw, Ys(limit)); g.stroke();
    g.setLineDash([]);
  }
  const line = (colour, y) => {
    g.strokeStyle = colour;
    g.lineWidth = 2;
    g.beginPath();
    waypoints.forEach((p, i) => (i ? g.lineTo(X(p.s_m), y(p)) : g.moveTo(X(p.s_m), y(p))));
    g.stroke();
  };
  line(slopeInk, (p) => Ys(p.slope_deg));
  line(ink, (p) => Yz(p.z));
}

/** A short name for a finished job, for lists. */
export function jobLabel(view, n) {
  const t = (view.created_at || "").slice(11, 19);
  return `${n ? `#${n} ` : ""}${view.algorithm} ${t} ${view.id.slice(0, 8)}`;
}

/** Two finished jobs (full JobViews, results included) side by side. */
export async function renderCompare(box, a, b, urls) {
  for (const u of urls.splice(0)) URL.revokeObjectURL(u);
  box.replaceChildren();
  const table = node("table", { class: "compare-table" });
  const cap = node("caption", {}, "Figures of results A and B");
  const head = node("tr");
  head.append(node("th", { scope: "col" }, ""), node("th", { scope: "col" }, `A: ${jobLabel(a)}`), node("th", { scope: "col" }, `B: ${jobLabel(b)}`));
  const thead = node("thead");
  thead.append(head);
  const tbody = node("tbody");
  const fa = figures(a.result), fb = new Map(figures(b.result));
  for (const [k, v] of fa) {
    const tr = node("tr");
    tr.append(node("th", { scope: "row" }, k), node("td", {}, v), node("td", {}, fb.get(k) ?? "–"));
    tbody.append(tr);
  }
  table.append(cap, thead, tbody);
  const pics = node("div", { class: "compare-pics" });
  box.append(table, pics);
  for (const [name, job] of [["A", a], ["B", b]]) {
    const fig = node("figure");
    const img = node("img", { alt: `Result ${name}: map and profile of job ${job.id}` });
    fig.append(img, node("figcaption", {}, `${name}: ${jobLabel(job)}`));
    pics.append(fig);
    try {
      const url = await objectUrl(`/v1/jobs/${job.id}/result.png`);
      urls.push(url);
      img.src = url;
    } catch (e) {
      fig.append(node("p", { class: "hint" }, `No picture: ${e.message}`));
    }
  }
}
