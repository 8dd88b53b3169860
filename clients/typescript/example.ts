// A small ground-station program against the types openapi-typescript generates
// from openapi/openapi.json (clients/typescript/run.sh): it must type-check with
// `tsc --noEmit`. It builds a job request, submits it, polls and reads the typed
// result; it is checked, not run, in CI.
import type { components, paths } from "./generated/schema";

type Schemas = components["schemas"];
type JobRequest = Schemas["JobRequest"];
type JobView = Schemas["JobView"];
type JobResult = Schemas["JobResult"];
type Problem = Schemas["Problem"];
type Accepted = paths["/v1/jobs"]["post"]["responses"][202]["content"]["application/json"];

const request: JobRequest = {
  terrain: { generator: "fractal", rows: 256, cols: 256, cell_size: 0.5, seed: 7 },
  start: { row: 10, col: 10 },
  goal: { row: 240, col: 230 },
  planner: { algorithm: "astar", heuristic: "octile" },
  cost: { model: "energy-v1" },
  simulate: true,
};

/** A path job's result, or undefined for the other kinds (reachability, matrix). */
function asPath(view: JobView): JobResult | undefined {
  const r = view.result;
  return r && "waypoints" in r ? r : undefined;
}

async function plan(base: string, key: string): Promise<void> {
  const headers = { "content-type": "application/json", authorization: `Bearer ${key}` };
  const res = await fetch(`${base}/v1/jobs`, { method: "POST", headers, body: JSON.stringify(request) });
  if (res.status !== 202) {
    const problem = (await res.json()) as Problem;
    const fields = (problem.errors ?? []).map((e) => `${e.field}: ${e.message}`);
    throw new Error(`${problem.type}: ${problem.detail} ${fields.join("; ")}`);
  }
  const accepted = (await res.json()) as Accepted;
  let view: JobView = accepted;
  while (view.status === "queued" || view.status === "running") {
    await new Promise((r) => setTimeout(r, 100));
    view = (await (await fetch(`${base}/v1/jobs/${view.id}`, { headers })).json()) as JobView;
  }
  const result = asPath(view);
  if (!result) {
    throw new Error(`job ${view.id} ended ${view.status}: ${view.error?.detail ?? "no path result"}`);
  }
  const slopes = result.waypoints.map((w) => w.slope_deg.toFixed(1));
  const verdict = result.simulation?.verdict.feasible ? "feasible" : "not feasible";
  console.log(`${result.path.length_m.toFixed(1)} m, ${result.path.energy_wh ?? 0} Wh, ${verdict}`);
  console.log(`slopes at the waypoints: ${slopes.join(", ")}`);
}

void plan("http://127.0.0.1:8080", "key");
