// The terrain map: the server's render.png with an SVG overlay for the points and
// the path. Pixels and map coordinates are related by the render's world file
// (render.pgw), so the overlay stays right whatever the picture's layout.

import { call, objectUrl } from "./api.js";

/** The six numbers of an ESRI world file: [A, D, B, E, C, F]. */
export function parseWorldFile(text) {
  const v = text.trim().split(/\s+/).map(Number);
  if (v.length !== 6 || v.some((n) => !Number.isFinite(n)) || v[0] === 0 || v[3] === 0) {
    throw new Error("the world file is not six numbers");
  }
  return v;
}

/** Image pixel (continuous: pixel i spans [i, i+1)) of map point (x, y). */
export function toPixel(w, x, y) {
  return [(x - w[4]) / w[0] + 0.5, (y - w[5]) / w[3] + 0.5];
}

/** Map point of image pixel (px, py). */
export function toWorld(w, px, py) {
  return [w[4] + (px - 0.5) * w[0], w[5] + (py - 0.5) * w[3]];
}

const fmt = (v) => v.toFixed(1);

export class MapView {
  /** `onPlace(x, y)` is called when the operator clicks or presses Enter on the map. */
  constructor(root, onPlace) {
    this.root = root;
    this.img = root.querySelector("img");
    this.svg = root.querySelector("svg");
    this.empty = root.querySelector(".empty");
    this.readout = document.getElementById(root.getAttribute("aria-describedby"));
    this.ns = this.svg.namespaceURI;
    this.onPlace = onPlace;
    this.terrain = null;
    this.world = null;
    this.url = null;
    this.token = 0;
    this.markers = [];
    this.path = null;
    this.cursor = null;
    this.highlighted = null;
    root.addEventListener("click", (e) => this.click(e));
    root.addEventListener("mousemove", (e) => this.hover(e));
    root.addEventListener("keydown", (e) => this.key(e));
    root.addEventListener("focus", () => this.showCursor());
    root.addEventListener("blur", () => this.draw());
  }

  /** Shows `terrain` (a TerrainInfo) shaded as a hillshade or as slope classes at `limit`. */
  async show(terrain, shade, limit) {
    const token = ++this.token;
    const base = `/v1/terrains/${encodeURIComponent(terrain.id)}`;
    const query = shade === "classes" && Number.isFinite(limit) ? `?max_slope_deg=${limit}` : "";
    const [url, world] = await Promise.all([
      objectUrl(`${base}/render.png${query}`),
      call(`${base}/render.pgw`).then((r) => r.text()).then(parseWorldFile),
    ]);
    if (token !== this.token) {
      URL.revokeObjectURL(url);
      return;
    }
    await new Promise((resolve, reject) => {
      this.img.onload = resolve;
      this.img.onerror = () => reject(new Error("the map image did not load"));
      this.img.src = url;
    });
    if (this.url) URL.revokeObjectURL(this.url);
    this.url = url;
    this.terrain = terrain;
    this.world = world;
    this.img.hidden = false;
    this.img.alt = `Map of terrain ${terrain.id.slice(0, 12)}, ${shade === "classes" ? `slope classes at ${limit} degrees` : "hillshade with slope colours"}`;
    this.empty.hidden = true;
    const { naturalWidth: w, naturalHeight: h } = this.img;
    this.svg.setAttribute("viewBox", `0 0 ${w} ${h}`);
    this.scale = Math.max(w, h) / 400;
    if (!this.cursor || !this.inside(...toWorld(world, ...this.cursor))) {
      const c = this.centre();
      this.cursor = toPixel(world, c[0], c[1]);
    }
    this.draw();
  }

  /** The map's bounds in map coordinates: [xmin, ymin, xmax, ymax] (cell edges). */
  bounds() {
    const t = this.terrain;
    const s = t.cell_size;
    return [t.origin[0] - s / 2, t.origin[1] - s / 2, t.origin[0] + (t.cols - 0.5) * s, t.origin[1] + (t.rows - 0.5) * s];
  }

  centre() {
    const [x0, y0, x1, y1] = this.bounds();
    return [(x0 + x1) / 2, (y0 + y1) / 2];
  }

  inside(x, y) {
    if (!this.terrain) return false;
    const [x0, y0, x1, y1] = this.bounds();
    return x >= x0 && x <= x1 && y >= y0 && y <= y1;
  }

  /** Row and column of the cell holding (x, y), row 0 the southern one. */
  cellOf(x, y) {
    const t = this.terrain;
    return [Math.round((y - t.origin[1]) / t.cell_size), Math.round((x - t.origin[0]) / t.cell_size)];
  }

  describe(x, y) {
    const [r, c] = this.cellOf(x, y);
    return `x ${fmt(x)}, y ${fmt(y)} (row ${r}, col ${c})`;
  }

  pixelOfEvent(e) {
    const rect = this.img.getBoundingClientRect();
    return [
      ((e.clientX - rect.left) * this.img.naturalWidth) / rect.width,
      ((e.clientY - rect.top) * this.img.naturalHeight) / rect.height,
    ];
  }

  click(e) {
    if (!this.world) return;
    const [x, y] = toWorld(this.world, ...this.pixelOfEvent(e));
    if (!this.inside(x, y)) {
      this.readout.textContent = "That is outside the map.";
      return;
    }
    this.onPlace(x, y);
  }

  hover(e) {
    if (!this.world) return;
    const [x, y] = toWorld(this.world, ...this.pixelOfEvent(e));
    this.readout.textContent = this.inside(x, y) ? this.describe(x, y) : "";
  }

  /** Arrow keys move the cross by about a hundredth of the map (Shift: a tenth); Enter places. */
  key(e) {
    if (!this.world) return;
    const step = (Math.max(this.img.naturalWidth, this.img.naturalHeight) / 100) * (e.shiftKey ? 10 : 1);
    const moves = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, -step], ArrowDown: [0, step] };
    if (moves[e.key]) {
      e.preventDefault();
      const [dx, dy] = moves[e.key];
      const next = [this.cursor[0] + dx, this.cursor[1] + dy];
      if (this.inside(...toWorld(this.world, ...next))) this.cursor = next;
      this.showCursor();
    } else if (e.key === "Enter" || e.key === " ") {
      e.preventDefault();
      const [x, y] = toWorld(this.world, ...this.cursor);
      this.onPlace(x, y);
    }
  }

  showCursor() {
    if (!this.world || !this.cursor) return;
    this.draw();
    const [x, y] = toWorld(this.world, ...this.cursor);
    this.readout.textContent = `Cross at ${this.describe(x, y)}. Enter places the point.`;
  }

  /** Points to mark: [{kind: "start"|"goal"|"via", x, y, label}]. */
  setMarkers(markers) {
    this.markers = markers;
    this.draw();
  }

  /** The planned path as [[x, y, z], ...] and its waypoints [{x, y}], or null. */
  setPath(path) {
    this.path = path;
    this.draw();
  }

  /** Rings waypoint `i` (or none for null), as the table row under the pointer asks. */
  highlight(i) {
    this.highlighted = i;
    this.draw();
  }

  el(name, attrs, parent) {
    const e = document.createElementNS(this.ns, name);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
    (parent || this.svg).append(e);
    return e;
  }

  draw() {
    this.svg.replaceChildren();
    if (!this.world) return;
    const k = this.scale;
    const px = (x, y) => toPixel(this.world, x, y);
    if (this.path && this.path.points.length) {
      const pts = this.path.points.map((p) => px(p[0], p[1]).map((v) => v.toFixed(2)).join(",")).join(" ");
      this.el("polyline", { class: "path-halo", points: pts, "stroke-width": 5 * k });
      this.el("polyline", { class: "path", points: pts, "stroke-width": 2.5 * k, "data-points": this.path.points.length });
      this.path.waypoints.forEach((w, i) => {
        const [cx, cy] = px(w.x, w.y);
        this.el("circle", { class: "wp", cx, cy, r: 2.5 * k, "stroke-width": 1.2 * k });
        if (i === this.highlighted) this.el("circle", { class: "wp-hi", cx, cy, r: 7 * k, "stroke-width": 2.5 * k });
      });
    }
    for (const m of this.markers) {
      const [cx, cy] = px(m.x, m.y);
      this.el("circle", { class: `marker ${m.kind}`, cx, cy, r: 5.5 * k, "stroke-width": 1.5 * k });
      if (m.label) {
        const t = this.el("text", { class: "marker-label", x: cx + 7 * k, y: cy - 6 * k, "font-size": 12 * k });
        t.textContent = m.label;
      }
    }
    if (this.cursor && document.activeElement === this.root) {
      const [cx, cy] = this.cursor;
      const g = this.el("g", { class: "cursor", "stroke-width": 1.5 * k });
      this.el("line", { x1: cx - 9 * k, y1: cy, x2: cx + 9 * k, y2: cy }, g);
      this.el("line", { x1: cx, y1: cy - 9 * k, x2: cx, y2: cy + 9 * k }, g);
    }
  }
}
