// The operator console: pick or upload a terrain, place start, goal and via points,
// plan, follow the job, and read, compare and download its results. A plain ES
// module over the public API (no build step, nothing from anywhere but this server).

import { ProblemError, apiKey, call, download, fieldErrors, followJob, getJson, postJson, setApiKey } from "./api.js";
import { MapView } from "./map.js";
import { drawProfile, jobLabel, renderCompare, renderSummary, renderTable, renderVerdict } from "./results.js";

const $ = (id) => document.getElementById(id);
const TERRAINS_ITEM = "rover-planner.terrains";
const GRID = new Set(["astar", "dijkstra", "thesis-astar"]);
const FORMAT_OF = { tif: "geotiff", tiff: "geotiff", asc: "asc", png: "png16" };

const state = {
  terrain: null, // TerrainInfo
  points: { start: null, goal: null, via: [] }, // each {frame: "map"|"lonlat", a, b}
  job: null, // id of the job being followed or shown
  limit: 30, // the request's slope limit, for the profile
  waypoints: null, // the shown result's, to redraw the profile
  stream: null, // AbortController of the event stream
  finished: new Map(), // id -> label, for the comparison
  compareUrls: [],
};

const map = new MapView($("map"), placeClicked);

// ---- status lines and errors ------------------------------------------------

function say(id, text) {
  $(id).textContent = text;
}

function clearErrors() {
  const box = $("errors");
  box.hidden = true;
  box.replaceChildren();
  for (const e of document.querySelectorAll("[aria-invalid]")) e.removeAttribute("aria-invalid");
  for (const e of document.querySelectorAll(".field-error")) e.remove();
}

/** The control a problem's field names: the longest `data-field` that prefixes it. */
function controlFor(field) {
  let best = null;
  for (const el of document.querySelectorAll("[data-field]")) {
    const f = el.dataset.field;
    const hit = field === f || field.startsWith(`${f}.`) || field.startsWith(`${f}[`);
    if (hit && (!best || f.length > best.dataset.field.length)) best = el;
  }
  return best;
}

/** Shows a problem+json answer, each invalid field beside its control. */
function showProblem(problem, what) {
  clearErrors();
  const box = $("errors");
  const h = document.createElement("p");
  h.className = "errors-head";
  h.textContent = `${what}: ${problem.title || "error"}${problem.status ? ` (${problem.status})` : ""}`;
  box.append(h);
  const errs = fieldErrors(problem);
  // The detail of a one-field problem is often that field's message: say it once.
  if (problem.detail && !errs.some((e) => e.message === problem.detail || problem.detail.endsWith(e.message))) {
    const d = document.createElement("p");
    d.textContent = problem.detail;
    box.append(d);
  }
  if (errs.length) {
    const ul = document.createElement("ul");
    errs.forEach((e, i) => {
      const li = document.createElement("li");
      const code = document.createElement("code");
      code.textContent = e.field;
      li.append(code, `: ${e.message}`);
      const el = controlFor(e.field);
      if (el) {
        const target = el.matches("input, select") ? el : el.querySelector("input, select, button") || el;
        target.setAttribute("aria-invalid", "true");
        const msg = document.createElement("span");
        msg.className = "field-error";
        msg.id = `field-error-${i}`;
        msg.textContent = e.message;
        (el.closest(".row, .point") || el).append(msg);
        target.setAttribute("aria-describedby", msg.id);
        const go = document.createElement("button");
        go.type = "button";
        go.className = "link";
        go.textContent = "go to field";
        go.addEventListener("click", () => target.focus());
        li.append(" ", go);
      }
      ul.append(li);
    });
    box.append(ul);
  }
  box.hidden = false;
  box.scrollIntoView({ block: "nearest" });
}

function report(e, what) {
  if (e instanceof ProblemError) showProblem(e.problem, what);
  else showProblem({ title: "error", detail: String(e.message || e) }, what);
}

// ---- the API key and the server ---------------------------------------------

async function checkServer() {
  try {
    const r = await getJson("/readyz").catch((e) => (e.problem && e.problem.ready !== undefined ? e.problem : Promise.reject(e)));
    let text = r.ready ? `Server ready, ${r.queue_depth}/${r.queue_capacity} queued.` : "Server draining.";
    try {
      await call("/v1/jobs?page_size=1");
    } catch (e) {
      if (e.problem && e.problem.status === 401) text += apiKey() ? " The API key was refused." : " This server needs an API key.";
    }
    say("server-status", text);
  } catch (e) {
    say("server-status", `Server unreachable: ${e.message}`);
  }
}

function initKey() {
  const input = $("api-key");
  input.value = apiKey();
  input.addEventListener("change", () => {
    setApiKey(input.value.trim());
    checkServer();
    refreshJobs();
  });
  $("key-forget").addEventListener("click", () => {
    input.value = "";
    setApiKey("");
    checkServer();
  });
}

// ---- terrains ---------------------------------------------------------------

function rememberedTerrains() {
  try {
    return JSON.parse(sessionStorage.getItem(TERRAINS_ITEM) || "[]");
  } catch {
    return [];
  }
}

function listTerrains(selected) {
  const pick = $("terrain-pick");
  const list = rememberedTerrains();
  pick.replaceChildren();
  if (!list.length) pick.append(new Option("(none yet)", ""));
  for (const t of list) pick.append(new Option(`${t.name} (${t.rows} × ${t.cols}, ${t.id.slice(0, 8)})`, t.id));
  if (selected) pick.value = selected;
}

function remember(info, name) {
  const list = rememberedTerrains().filter((t) => t.id !== info.id);
  list.unshift({ id: info.id, name, rows: info.rows, cols: info.cols });
  sessionStorage.setItem(TERRAINS_ITEM, JSON.stringify(list.slice(0, 20)));
  listTerrains(info.id);
}

async function openTerrain(info) {
  state.terrain = info;
  const crs = info.crs ? info.crs.name : "local metres, no CRS";
  const hi = info.stats && info.stats.height_max, lo = info.stats && info.stats.height_min;
  say(
    "terrain-info",
    `${info.rows} × ${info.cols} cells of ${info.cell_size} m; ${crs}` +
      (Number.isFinite(lo) ? `; heights ${lo.toFixed(1)} – ${hi.toFixed(1)} m` : "") +
      `; ${(info.traversable_share * 100).toFixed(1)} % traversable at 30°.`,
  );
  clearPoints();
  clearResult();
  // lon/lat needs a CRS to be turned into the terrain's metres
  for (const side of ["start", "goal", "via-new"]) $(`${side}-frame`).options[1].disabled = !info.crs;
  await showMap();
}

async function showMap() {
  if (!state.terrain) return;
  const shade = document.querySelector("input[name=shade]:checked").value;
  try {
    await map.show(state.terrain, shade, Number($("max-slope").value));
  } catch (e) {
    report(e, "Map");
  }
}

async function upload() {
  const file = $("terrain-file").files[0];
  if (!file) return;
  clearErrors();
  const format = $("terrain-format").value || FORMAT_OF[(file.name.split(".").pop() || "").toLowerCase()];
  if (!format) {
    showProblem({ title: "Unknown file type", errors: [{ field: "format", message: "choose the file's format" }] }, "Upload");
    return;
  }
  const q = new URLSearchParams({ format });
  if (format === "png16") {
    if ($("cell-size").value) q.set("cell_size", $("cell-size").value);
    if ($("z-scale").value) q.set("z_scale", $("z-scale").value);
    if ($("z-offset").value) q.set("z_offset", $("z-offset").value);
  }
  say("terrain-info", `Uploading ${file.name} (${(file.size / 1e6).toFixed(1)} MB)…`);
  try {
    const res = await call(`/v1/terrains?${q}`, {
      method: "POST",
      headers: { "content-type": "application/octet-stream" },
      body: file,
    });
    const info = await res.json();
    remember(info, file.name);
    await openTerrain(info);
  } catch (e) {
    say("terrain-info", "");
    report(e, "Upload");
  }
}

async function openById(id) {
  if (!id) return;
  clearErrors();
  try {
    const info = await getJson(`/v1/terrains/${encodeURIComponent(id)}`);
    const known = rememberedTerrains().find((t) => t.id === info.id);
    remember(info, known ? known.name : `terrain ${info.id.slice(0, 8)}`);
    await openTerrain(info);
  } catch (e) {
    report(e, "Terrain");
  }
}

function initTerrain() {
  listTerrains();
  const png = () => {
    for (const e of document.querySelectorAll(".png-only")) e.hidden = $("terrain-format").value !== "png16";
  };
  png();
  $("terrain-format").addEventListener("change", png);
  $("terrain-file").addEventListener("change", upload);
  $("terrain-pick").addEventListener("change", (e) => openById(e.target.value));
  $("terrain-open").addEventListener("click", () => openById($("terrain-id").value.trim()));
  $("terrain-id").addEventListener("keydown", (e) => {
    if (e.key === "Enter") {
      e.preventDefault();
      openById(e.target.value.trim());
    }
  });
  for (const r of document.querySelectorAll("input[name=shade]")) r.addEventListener("change", showMap);
  let timer = null;
  $("max-slope").addEventListener("input", () => {
    clearTimeout(timer);
    if (document.querySelector("input[name=shade]:checked").value === "classes") timer = setTimeout(showMap, 400);
  });
}

// ---- points -----------------------------------------------------------------

/** The start, goal and new-via editors: a frame and two numbers each. */
function pointEditor(side, title) {
  const box = $(`point-${side}`);
  box.innerHTML = "";
  const row = document.createElement("div");
  row.className = "row";
  const frameLabel = document.createElement("label");
  frameLabel.htmlFor = `${side}-frame`;
  frameLabel.textContent = title;
  const frame = document.createElement("select");
  frame.id = `${side}-frame`;
  frame.append(new Option("map x/y, m", "map"), new Option("lon/lat, °", "lonlat"));
  row.append(frameLabel, frame);
  const nums = document.createElement("div");
  nums.className = "row nums";
  for (const k of ["a", "b"]) {
    const l = document.createElement("label");
    l.htmlFor = `${side}-${k}`;
    const i = document.createElement("input");
    i.id = `${side}-${k}`;
    i.type = "number";
    i.step = "any";
    i.inputMode = "decimal";
    nums.append(l, i);
  }
  box.append(row, nums);
  const relabel = () => {
    const [a, b] = frame.value === "map" ? ["x", "y"] : ["lon", "lat"];
    nums.querySelector(`label[for=${side}-a]`).textContent = `${title} ${a}`;
    nums.querySelector(`label[for=${side}-b]`).textContent = `${title} ${b}`;
  };
  relabel();
  frame.addEventListener("change", () => {
    relabel();
    readEditor(side);
  });
  for (const k of ["a", "b"]) $(`${side}-${k}`).addEventListener("change", () => readEditor(side));
}

function editorValue(side) {
  const a = $(`${side}-a`).value, b = $(`${side}-b`).value;
  if (a === "" || b === "") return null;
  return { frame: $(`${side}-frame`).value, a: Number(a), b: Number(b) };
}

function readEditor(side) {
  if (side === "via-new") return;
  state.points[side] = editorValue(side);
  drawMarkers();
}

function writeEditor(side, p) {
  $(`${side}-frame`).value = p ? p.frame : "map";
  $(`${side}-frame`).dispatchEvent(new Event("change"));
  $(`${side}-a`).value = p ? +p.a.toFixed(p.frame === "map" ? 1 : 7) : "";
  $(`${side}-b`).value = p ? +p.b.toFixed(p.frame === "map" ? 1 : 7) : "";
  readEditor(side);
}

const asText = (p) => (p.frame === "map" ? `x ${p.a.toFixed(1)}, y ${p.b.toFixed(1)}` : `lon ${p.a}, lat ${p.b}`);

function listVia() {
  const ol = $("via-list");
  ol.replaceChildren();
  state.points.via.forEach((p, i) => {
    const li = document.createElement("li");
    li.append(`${asText(p)} `);
    const rm = document.createElement("button");
    rm.type = "button";
    rm.className = "link";
    rm.textContent = "remove";
    rm.setAttribute("aria-label", `Remove via point ${i + 1}`);
    rm.addEventListener("click", () => {
      state.points.via.splice(i, 1);
      listVia();
      drawMarkers();
    });
    li.append(rm);
    ol.append(li);
  });
  drawMarkers();
}

/** Where the last job put each point it was given (the cell it snapped to), by point. */
const resolved = new WeakMap();

/** Marks each point: where a job resolved it, else where it was clicked or typed in
 * map metres (a lon/lat point that no job has resolved yet has no place on the map). */
function drawMarkers() {
  const m = [];
  const add = (p, kind, label) => {
    const at = p && (resolved.get(p) || (p.frame === "map" ? { x: p.a, y: p.b } : null));
    if (at) m.push({ kind, x: at.x, y: at.y, label });
  };
  add(state.points.start, "start", "S");
  state.points.via.forEach((p, i) => add(p, "via", String(i + 1)));
  add(state.points.goal, "goal", "G");
  map.setMarkers(m);
}

function placeClicked(x, y) {
  const mode = document.querySelector("input[name=place]:checked").value;
  const p = { frame: "map", a: x, b: y };
  if (mode === "via") {
    state.points.via.push(p);
    listVia();
  } else {
    writeEditor(mode, p);
    if (mode === "start") $("place-goal").checked = true;
  }
  say("map-readout", `${mode} placed at ${map.describe(x, y)}.`);
}

function clearPoints() {
  writeEditor("start", null);
  writeEditor("goal", null);
  state.points.via = [];
  $("place-start").checked = true;
  listVia();
}

function initPoints() {
  pointEditor("start", "Start");
  pointEditor("goal", "Goal");
  pointEditor("via-new", "New via");
  $("via-add").addEventListener("click", () => {
    const p = editorValue("via-new");
    if (!p) {
      showProblem({ title: "No via point", errors: [{ field: "via", message: "type both numbers of the new via point first" }] }, "Via");
      return;
    }
    state.points.via.push(p);
    writeEditor("via-new", null);
    listVia();
  });
  $("points-clear").addEventListener("click", clearPoints);
}

// ---- planning ---------------------------------------------------------------

const location = (p) => (p.frame === "map" ? { x: p.a, y: p.b } : { lon: p.a, lat: p.b });

function request() {
  const algorithm = $("algorithm").value;
  const planner = { algorithm };
  if (GRID.has(algorithm)) planner.connectivity = Number($("connectivity").value);
  const constraints = { max_slope_deg: Number($("max-slope").value) };
  if ($("max-step").value !== "") constraints.max_step_m = Number($("max-step").value);
  if ($("clearance").value !== "") constraints.clearance_m = Number($("clearance").value);
  const req = { terrain: { id: state.terrain.id }, planner, constraints, cost: { model: $("cost-model").value } };
  if (state.points.start) req.start = location(state.points.start);
  if (state.points.goal) req.goal = location(state.points.goal);
  if (state.points.via.length) req.via = state.points.via.map(location);
  if ($("simulate").checked) req.simulate = true;
  return req;
}

function clearResult() {
  map.setPath(null);
  $("summary").replaceChildren();
  $("waypoints").tBodies[0].replaceChildren();
  state.waypoints = null;
  $("verdict").className = "verdict";
  $("verdict").replaceChildren(Object.assign(document.createElement("p"), { className: "hint", textContent: "Plan a path to see its verdict." }));
  drawProfile($("profile"), null);
  for (const b of ["dl-geojson", "dl-csv", "dl-png"]) $(b).disabled = true;
}

function progress(view) {
  const bar = $("progress");
  const n = view.progress ? view.progress.expanded.toLocaleString("en") : "0";
  if (view.status === "queued" || view.status === "running") {
    bar.removeAttribute("value"); // indeterminate
    say("job-status", `Job ${view.id.slice(0, 8)} ${view.status}${view.status === "running" ? `: ${n} nodes expanded` : ""}…`);
  } else {
    bar.value = view.status === "succeeded" ? 1 : 0;
    say("job-status", `Job ${view.id.slice(0, 8)} ${view.status}${view.status === "succeeded" ? ` (${n} nodes expanded)` : ""}.`);
  }
}

async function pollUntilDone(id) {
  for (;;) {
    const v = await getJson(`/v1/jobs/${id}`);
    progress(v);
    if (!["queued", "running"].includes(v.status)) return v;
    await new Promise((r) => setTimeout(r, 500));
  }
}

async function plan(e) {
  e.preventDefault();
  clearErrors();
  if (!state.terrain) {
    showProblem({ title: "No terrain", errors: [{ field: "terrain", message: "upload or open a terrain first" }] }, "Plan");
    return;
  }
  if (state.stream) state.stream.abort();
  let view;
  try {
    view = await postJson("/v1/jobs", request());
  } catch (err) {
    report(err, "Plan");
    return;
  }
  state.limit = Number($("max-slope").value);
  state.planned = { id: view.id, start: state.points.start, goal: state.points.goal, via: [...state.points.via] };
  state.job = view.id;
  $("cancel").disabled = false;
  progress(view);
  const ctl = new AbortController();
  state.stream = ctl;
  let last = null;
  try {
    last = await followJob(view.id, progress, ctl.signal);
  } catch (err) {
    if (ctl.signal.aborted) return;
  }
  try {
    if (!last || ["queued", "running"].includes(last.status)) last = await pollUntilDone(view.id);
    if (state.job !== view.id) return;
    $("cancel").disabled = true;
    if (last.status === "succeeded") {
      showJob(await getJson(`/v1/jobs/${view.id}`));
    } else if (last.error) {
      showProblem(last.error, `Job ${last.status}`);
    }
  } catch (err) {
    report(err, "Job");
  }
}

function showJob(job) {
  const r = job.result;
  state.job = job.id;
  if (!r || !r.path) {
    showProblem({ title: "Not a path", detail: "this job's result has no path to show" }, "Result");
    return;
  }
  map.setPath({ points: r.path.points, waypoints: r.waypoints });
  const planned = state.planned && state.planned.id === job.id ? state.planned : null;
  if (planned) {
    if (planned.start) resolved.set(planned.start, r.start);
    if (planned.goal) resolved.set(planned.goal, r.goal);
    (r.legs || []).slice(0, -1).forEach((l, i) => planned.via[i] && resolved.set(planned.via[i], l.to));
  }
  drawMarkers();
  renderSummary($("summary"), r);
  renderVerdict($("verdict"), r);
  renderTable($("waypoints").tBodies[0], r.waypoints);
  state.waypoints = r.waypoints;
  drawProfile($("profile"), r.waypoints, state.limit);
  for (const b of ["dl-geojson", "dl-csv", "dl-png"]) $(b).disabled = false;
  addFinished(job);
}

// ---- finished jobs, comparison, downloads ------------------------------------

function addFinished(view) {
  if (state.finished.has(view.id)) return;
  const label = jobLabel(view, state.finished.size + 1);
  state.finished.set(view.id, label);
  for (const id of ["compare-a", "compare-b"]) $(id).append(new Option(label, view.id));
  const ids = [...state.finished.keys()];
  if (ids.length >= 2) {
    $("compare-a").value = ids[ids.length - 2];
    $("compare-b").value = ids[ids.length - 1];
  }
}

async function refreshJobs() {
  try {
    let token = "";
    for (let page = 0; page < 5; page++) {
      const p = await getJson(`/v1/jobs?status=succeeded&page_size=100${token ? `&page_token=${encodeURIComponent(token)}` : ""}`);
      p.jobs.forEach(addFinished);
      if (!p.next_page_token) break;
      token = p.next_page_token;
    }
  } catch {
    // without a (valid) key there is nothing to list; the status line says so
  }
}

async function compare() {
  const a = $("compare-a").value, b = $("compare-b").value;
  clearErrors();
  if (!a || !b) {
    showProblem({ title: "Pick two results", errors: [{ field: "compare", message: "plan or list at least two jobs" }] }, "Compare");
    return;
  }
  try {
    const [ja, jb] = await Promise.all([getJson(`/v1/jobs/${a}`), getJson(`/v1/jobs/${b}`)]);
    if (!ja.result?.path || !jb.result?.path) throw new Error("both jobs must be finished path jobs");
    await renderCompare($("compare-out"), ja, jb, state.compareUrls);
  } catch (e) {
    report(e, "Compare");
  }
}

function initResults() {
  const dl = (fmt, ext) => () =>
    state.job && download(`/v1/jobs/${state.job}/result.${fmt}`, `rover-${state.job.slice(0, 8)}.${ext}`).catch((e) => report(e, "Download"));
  $("dl-geojson").addEventListener("click", dl("geojson", "geojson"));
  $("dl-csv").addEventListener("click", dl("csv", "csv"));
  $("dl-png").addEventListener("click", dl("png", "png"));
  $("compare-go").addEventListener("click", compare);
  $("jobs-refresh").addEventListener("click", refreshJobs);
  $("cancel").addEventListener("click", async () => {
    if (!state.job) return;
    try {
      progress(await call(`/v1/jobs/${state.job}`, { method: "DELETE" }).then((r) => r.json()));
    } catch (e) {
      report(e, "Cancel");
    }
  });
  const grid = () => {
    for (const e of document.querySelectorAll(".grid-only")) e.hidden = !GRID.has($("algorithm").value);
  };
  grid();
  $("algorithm").addEventListener("change", grid);
  $("plan-form").addEventListener("submit", plan);
  // The waypoint under the pointer is ringed on the map.
  const body = $("waypoints").tBodies[0];
  body.addEventListener("mouseover", (e) => {
    const tr = e.target.closest("tr");
    if (tr) map.highlight(tr.sectionRowIndex);
  });
  body.addEventListener("mouseleave", () => map.highlight(null));
  window.addEventListener("resize", () => drawProfile($("profile"), state.waypoints, state.limit));
}

initKey();
initTerrain();
initPoints();
initResults();
clearResult();
checkServer();
refreshJobs();
