// Drives the operator console in headless chromium against a running server:
// upload a GeoTIFF through the page, click start and goal on the map, plan with the
// simulation, and check what an operator would see. Starts nothing itself.
//
//   node console.mjs BASE_URL DEM.tif [--key KEY] [--shot out.png] [--chromium PATH]
//                    [--assets src/api/console]
//
// --assets serves the page's own files from that folder instead of the server's
// compiled-in copy, to try an edit without rebuilding the binary.
// With --key the server is expected to require that key: the page is first seen
// refusing to work without it.

import { chromium } from "playwright-core";
import { mkdirSync, readFileSync } from "node:fs";
import { dirname } from "node:path";

const args = process.argv.slice(2);
const opt = (name, dflt) => {
  const i = args.indexOf(name);
  return i >= 0 ? args.splice(i, 2)[1] : dflt;
};
const key = opt("--key", "");
const shot = opt("--shot", "");
const executablePath = opt("--chromium", "/usr/bin/chromium");
const assets = opt("--assets", "");
const [base, dem] = args;
if (!base || !dem) {
  console.error("usage: node console.mjs BASE_URL DEM.tif [--key KEY] [--shot out.png]");
  process.exit(2);
}

let checks = 0;
function check(ok, what) {
  if (!ok) throw new Error(`FAILED: ${what}`);
  checks++;
  console.log(`ok - ${what}`);
}

const auth = key ? { Authorization: `Bearer ${key}` } : {};

const browser = await chromium.launch({
  executablePath,
  headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
});
try {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  if (assets) {
    const types = { html: "text/html", js: "text/javascript", css: "text/css" };
    await context.route(/\/($|console\/)/, async (route) => {
      const path = new URL(route.request().url()).pathname;
      const file = path === "/" ? "index.html" : path.slice("/console/".length);
      const upstream = await route.fetch();
      await route.fulfill({
        response: upstream,
        body: readFileSync(`${assets}/${file}`),
        headers: { ...upstream.headers(), "content-type": types[file.split(".").pop()] },
      });
    });
  }
  const page = await context.newPage();
  const problems = [];
  // The refusals this script provokes (401 before the key, 422 for a bad limit) are
  // logged by chromium as failed loads; any other error counts.
  page.on("console", (m) => {
    if (m.type() === "error" && !/status of (401|422)/.test(m.text())) problems.push(`console: ${m.text()}`);
  });
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
  // Anything the page asks of another origin breaks "offline, no CDN".
  const origin = new URL(base).origin;
  page.on("request", (r) => {
    const u = new URL(r.url());
    if (!["blob:", "data:"].includes(u.protocol) && u.origin !== origin) problems.push(`off-site request: ${r.url()}`);
  });

  const res = await page.goto(`${base}/`);
  check(res.status() === 200, "the console page loads");
  check((res.headers()["content-security-policy"] || "").includes("default-src 'none'"), "the page has its CSP");
  await page.waitForFunction(() => document.getElementById("server-status").textContent.length > 0);

  if (key) {
    await page.waitForFunction(() => /API key/.test(document.getElementById("server-status").textContent));
    check(/needs an API key/.test(await page.textContent("#server-status")), "without a key the page says the server needs one");
    await page.fill("#api-key", key);
    await page.press("#api-key", "Tab");
    await page.waitForFunction(() => !/API key/.test(document.getElementById("server-status").textContent));
    check(/ready/.test(await page.textContent("#server-status")), "with the key the server reads as ready");
  }

  // Upload through the page's own file input.
  await page.setInputFiles("#terrain-file", dem);
  await page.waitForSelector("#map-img:not([hidden])", { timeout: 30000 });
  await page.waitForFunction(() => document.getElementById("overlay").getAttribute("viewBox"));
  const info = await page.textContent("#terrain-info");
  check(/400 × 400 cells of 1 m; NAD83 \/ UTM zone 15N/.test(info), `the terrain is described: ${info.trim()}`);
  const terrainId = await page.inputValue("#terrain-pick");
  check(/^t-[0-9a-f]{16,}$/.test(terrainId), "the uploaded terrain is selected in the list");

  // Where to click: cells chosen here, placed on the picture by the world file and
  // the terrain's origin as the API reports them (not by the page's own code).
  const t = await (await page.request.get(`${base}/v1/terrains/${terrainId}`, { headers: auth })).json();
  const w = (await (await page.request.get(`${base}/v1/terrains/${terrainId}/render.pgw`, { headers: auth })).text())
    .trim()
    .split(/\s+/)
    .map(Number);
  const box = await page.locator("#map-img").boundingBox();
  const natural = await page.evaluate(() => {
    const i = document.getElementById("map-img");
    return [i.naturalWidth, i.naturalHeight];
  });
  const screenOf = (row, col) => {
    const x = t.origin[0] + col * t.cell_size;
    const y = t.origin[1] + row * t.cell_size;
    const px = (x - w[4]) / w[0] + 0.5; // continuous image pixel
    const py = (y - w[5]) / w[3] + 0.5;
    return [box.x + (px * box.width) / natural[0], box.y + (py * box.height) / natural[1]];
  };
  const want = { start: [70, 60], goal: [330, 340] }; // [row, col], row 0 = south
  await page.check("#place-start");
  await page.mouse.click(...screenOf(...want.start));
  check(await page.isChecked("#place-goal"), "after the start, a click places the goal");
  await page.mouse.click(...screenOf(...want.goal));
  const sx = Number(await page.inputValue("#start-a"));
  check(Math.abs(sx - (t.origin[0] + 60)) < 1.5, `the start's x field shows the clicked point (${sx})`);
  check((await page.locator("#overlay circle.marker").count()) === 2, "two markers are drawn");

  check(await page.isChecked("#simulate"), "simulation is on by default");
  await page.click("#plan");
  const rows = page.locator("#waypoints tbody tr");
  // Either the table fills or the page shows a problem; one wait for both.
  await page.waitForFunction(
    () => document.querySelectorAll("#waypoints tbody tr").length > 0 || !document.getElementById("errors").hidden,
    null,
    { timeout: 90000 },
  );
  if (await page.isVisible("#errors")) throw new Error(`the plan failed: ${await page.textContent("#errors")}`);
  check((await rows.count()) === 30, "the waypoint table has 30 rows");
  const pts = (await page.getAttribute("#overlay polyline.path", "points")).trim().split(/\s+/);
  check(pts.length >= 2, `the path is drawn over the map (${pts.length} points)`);
  const [vw, vh] = (await page.getAttribute("#overlay", "viewBox")).split(" ").slice(2).map(Number);
  check(
    pts.every((p) => {
      const [x, y] = p.split(",").map(Number);
      return x >= 0 && x <= vw && y >= 0 && y <= vh;
    }),
    "every path point lies on the picture",
  );
  const verdict = await page.textContent("#verdict-text");
  check(/^(Feasible|Not feasible)/.test(verdict), `the verdict shows: ${verdict.slice(0, 70)}…`);
  check(/succeeded/.test(await page.textContent("#job-status")), "the progress line says succeeded");

  // The job the page submitted, read back from the API: it starts and ends at the clicked cells.
  const list = await (await page.request.get(`${base}/v1/jobs?status=succeeded`, { headers: auth })).json();
  const id = list.jobs[list.jobs.length - 1].id;
  const job = await (await page.request.get(`${base}/v1/jobs/${id}`, { headers: auth })).json();
  const near = (e, [r, c]) => Math.abs(e.row - r) <= 1 && Math.abs(e.col - c) <= 1;
  check(near(job.result.start, want.start), `the job starts at the clicked cell (${job.result.start.row}, ${job.result.start.col})`);
  check(near(job.result.goal, want.goal), `the job ends at the clicked cell (${job.result.goal.row}, ${job.result.goal.col})`);
  check(job.result.simulation && "feasible" in job.result.simulation.verdict, "the job was simulated");
  const first = await page.textContent("#waypoints tbody tr:first-child td:nth-child(5)");
  check(Math.abs(Number(first) - job.result.waypoints[0].z) < 0.01, "the table's first z is the result's");

  await page.hover("#waypoints tbody tr:nth-child(10)");
  check((await page.locator("#overlay circle.wp-hi").count()) === 1, "the waypoint under the pointer is ringed on the map");
  await page.mouse.move(0, 0);
  if (shot) {
    await page.evaluate(() => document.querySelector(".controls").scrollTo(0, 0));
    mkdirSync(dirname(shot), { recursive: true });
    await page.screenshot({ path: shot });
    console.log(`screenshot: ${shot}`);
  }

  // Downloads, with the key where there is one.
  const [csv] = await Promise.all([page.waitForEvent("download"), page.click("#dl-csv")]);
  const lines = readFileSync(await csv.path(), "utf8").trim().split("\n");
  check(lines.length === 31, `the CSV download has a header and 30 rows (${lines.length} lines)`);
  const [gj] = await Promise.all([page.waitForEvent("download"), page.click("#dl-geojson")]);
  check(JSON.parse(readFileSync(await gj.path(), "utf8")).type === "FeatureCollection", "the GeoJSON download is a FeatureCollection");
  const [png] = await Promise.all([page.waitForEvent("download"), page.click("#dl-png")]);
  check(readFileSync(await png.path()).subarray(1, 4).toString() === "PNG", "the PNG download is a PNG");

  // A second plan, by keyboard this time, and the two side by side.
  await page.selectOption("#algorithm", "dijkstra");
  await page.focus("#plan");
  await page.keyboard.press("Enter");
  await page.waitForFunction((prev) => !document.getElementById("job-status").textContent.includes(prev), id.slice(0, 8));
  await page.waitForFunction(() => /succeeded|failed/.test(document.getElementById("job-status").textContent), null, { timeout: 90000 });
  await page.waitForFunction(() => document.querySelectorAll("#compare-a option").length >= 2);
  check(/succeeded/.test(await page.textContent("#job-status")), "the second plan succeeded and is listed for comparison");
  await page.click("#compare-go");
  await page.waitForSelector(".compare-table");
  const heads = await page.locator(".compare-table thead th").allTextContents();
  check(heads.some((h) => h.includes("astar")) && heads.some((h) => h.includes("dijkstra")), "A and B are compared side by side");
  await page.waitForFunction(() => [...document.querySelectorAll(".compare-pics img")].every((i) => i.complete && i.naturalWidth > 0));
  check((await page.locator(".compare-pics img").count()) === 2, "both results' pictures are shown");
  if (shot) {
    const full = shot.replace(/\.png$/, "") + "-compare.png";
    await page.screenshot({ path: full, fullPage: true });
    console.log(`screenshot: ${full}`);
  }

  // The map by keyboard: focus it, move the cross, place a via point with Enter.
  await page.check("#place-via");
  await page.focus("#map");
  await page.keyboard.press("ArrowRight");
  await page.keyboard.press("Enter");
  check((await page.locator("#via-list li").count()) === 1, "Enter on the focused map places a via point");

  // A bad value is named beside its field.
  await page.fill("#max-slope", "95");
  await page.click("#plan");
  await page.waitForSelector("#errors:not([hidden])");
  check(await page.getAttribute("#max-slope", "aria-invalid") === "true", "an invalid slope limit is flagged on its field");
  check(/constraints\.max_slope_deg/.test(await page.textContent("#errors")), "the problem names the field");

  check(problems.length === 0, `no console errors or off-site requests${problems.length ? `: ${problems.join("; ")}` : ""}`);
  console.log(`${checks} passed, 0 failed`);
} finally {
  await browser.close();
}
