// Calls to the rover-planner API from the console: the key, problem+json errors,
// binary fetches turned into object URLs, and the job event stream read with
// fetch (EventSource cannot send an Authorization header).

const KEY_ITEM = "rover-planner.api-key";

/** The API key of this tab, or "" when none is set. */
export function apiKey() {
  return sessionStorage.getItem(KEY_ITEM) || "";
}

/** Remembers `key` for this tab only ("" forgets it). */
export function setApiKey(key) {
  if (key) sessionStorage.setItem(KEY_ITEM, key);
  else sessionStorage.removeItem(KEY_ITEM);
}

/** An RFC 9457 problem the server answered, or one made up for a network failure. */
export class ProblemError extends Error {
  constructor(problem) {
    super(problem.detail || problem.title || "request failed");
    this.problem = problem;
  }
}

function headers(extra) {
  const h = new Headers(extra || {});
  const key = apiKey();
  if (key) h.set("Authorization", `Bearer ${key}`);
  return h;
}

async function problemOf(res) {
  const type = res.headers.get("content-type") || "";
  if (type.includes("json")) {
    try {
      return await res.json();
    } catch {
      // fall through to the status line
    }
  }
  return { title: `HTTP ${res.status}`, status: res.status, detail: res.statusText || "request failed" };
}

/** `fetch` with the key; a non-2xx answer throws its problem. */
export async function call(path, init = {}) {
  let res;
  try {
    res = await fetch(path, { ...init, headers: headers(init.headers) });
  } catch (e) {
    throw new ProblemError({ title: "Network error", status: 0, detail: String(e.message || e) });
  }
  if (!res.ok) throw new ProblemError(await problemOf(res));
  return res;
}

/** A JSON answer. */
export async function getJson(path, init) {
  return (await call(path, init)).json();
}

/** POSTs `body` as JSON and returns the decoded answer. */
export async function postJson(path, body) {
  const res = await call(path, {
    method: "POST",
    headers: { "content-type": "application/json" },
    body: JSON.stringify(body),
  });
  return res.json();
}

/** A binary answer as an object URL (the caller revokes it). */
export async function objectUrl(path) {
  const blob = await (await call(path)).blob();
  return URL.createObjectURL(blob);
}

/** Saves what `path` answers as a file called `name`. */
export async function download(path, name) {
  const url = await objectUrl(path);
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/**
 * Follows `GET /v1/jobs/{id}/events`, calling `onView` with each job view, until the
 * stream ends (after the final state) or `signal` aborts. Resolves with the last view.
 */
export async function followJob(id, onView, signal) {
  const res = await call(`/v1/jobs/${encodeURIComponent(id)}/events`, {
    headers: { accept: "text/event-stream" },
    signal,
  });
  const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
  let buffer = "";
  let last = null;
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    buffer += value.replace(/\r\n?/g, "\n");
    let end;
    while ((end = buffer.indexOf("\n\n")) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      const data = block
        .split("\n")
        .filter((l) => l.startsWith("data:"))
        .map((l) => l.slice(5).replace(/^ /, ""))
        .join("\n");
      if (!data) continue; // a keep-alive comment
      last = JSON.parse(data);
      onView(last);
    }
  }
  return last;
}

/** "field: message" lines of a problem, with the field each names. */
export function fieldErrors(problem) {
  return Array.isArray(problem.errors) ? problem.errors : [];
}
