// apapf viewer: draws the session's state from /api/state and /api/stream and sends
// the user's changes to /api/task and /api/update. Plain canvas, no dependencies.
"use strict";

const viewer = (() => {
  const S = {
    scenario: null, obstacles: [], plan: null, priors: [], history: [], frame: null,
    field: null, fieldVersion: -1, fieldPlanSeq: -1, fieldLoading: false, planSeq: 0,
    worldVersion: 0, selected: null, drag: null, mode: "move",
    pending: [],        // changes sent, waiting for a plan made for their version
    latencies: [],      // {kind, version, ms}: change sent -> plan for it drawn
    firstDrawMs: null, connected: false, draws: 0,
  };
  const $ = (id) => document.getElementById(id);
  const canvas = $("map"), ctx = canvas.getContext("2d");
  const costCanvas = $("cost"), cctx = costCanvas.getContext("2d");
  let view = { scale: 1, ox: 0, oy: 0 };
  let drawQueued = false;

  // --- coordinates ---------------------------------------------------------
  function fit() {
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
    }
    if (!S.scenario) return;
    const [x0, y0, x1, y1] = S.scenario.bounds, pad = 12;
    const scale = Math.min((w - 2 * pad) / (x1 - x0), (h - 2 * pad) / (y1 - y0));
    view = {
      scale, dpr,
      ox: (w - scale * (x1 - x0)) / 2 - scale * x0,
      oy: (h + scale * (y1 - y0)) / 2 + scale * y0,
    };
  }
  const toScreen = (x, y) => [view.ox + view.scale * x, view.oy - view.scale * y];
  const toWorld = (px, py) => [(px - view.ox) / view.scale, (view.oy - py) / view.scale];

  // --- shapes --------------------------------------------------------------
  function rectCorners(o) {
    const [cx, cy] = o.center, [w, h] = o.size, a = o.angle || 0, c = Math.cos(a), s = Math.sin(a);
    return [[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]]
      .map(([u, v]) => [cx + c * u - s * v, cy + s * u + c * v]);
  }
  function carCorners(v, x, y, th) {
    const c = Math.cos(th), s = Math.sin(th), r = -v.rear_overhang, f = v.length - v.rear_overhang, hw = v.width / 2;
    return [[r, -hw], [f, -hw], [f, hw], [r, hw]].map(([u, w]) => [x + c * u - s * w, y + s * u + c * w]);
  }
  function pathShape(o) {
    if (o.type === "circle") {
      const [x, y] = toScreen(o.center[0], o.center[1]);
      ctx.moveTo(x + o.radius * view.scale, y);
      ctx.arc(x, y, o.radius * view.scale, 0, 2 * Math.PI);
    } else if (o.type === "rectangle" || o.type === "polygon") {
      const pts = o.type === "rectangle" ? rectCorners(o) : o.points;
      pts.forEach(([px, py], i) => { const [x, y] = toScreen(px, py); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
      ctx.closePath();
    } else if (o.type === "compound") {
      o.parts.forEach(pathShape);
    }
  }
  function inPolygon(pts, x, y) {
    let inside = false;
    for (let i = 0, j = pts.length - 1; i < pts.length; j = i++) {
      const [xi, yi] = pts[i], [xj, yj] = pts[j];
      if ((yi > y) !== (yj > y) && x < ((xj - xi) * (y - yi)) / (yj - yi) + xi) inside = !inside;
    }
    return inside;
  }
  function hits(o, x, y) {
    if (o.type === "circle") return Math.hypot(x - o.center[0], y - o.center[1]) <= o.radius;
    if (o.type === "rectangle") return inPolygon(rectCorners(o), x, y);
    if (o.type === "polygon") return inPolygon(o.points, x, y);
    if (o.type === "compound") return o.parts.some((p) => hits(p, x, y));
    return false;
  }
  function translated(o, dx, dy) {
    const c = JSON.parse(JSON.stringify(o));
    delete c.id;
    const move = (p) => {
      if (p.center) p.center = [p.center[0] + dx, p.center[1] + dy];
      if (p.points) p.points = p.points.map(([x, y]) => [x + dx, y + dy]);
      if (p.parts) p.parts.forEach(move);
    };
    move(c);
    return c;
  }

  // --- drawing -------------------------------------------------------------
  function requestDraw() {
    if (!drawQueued) { drawQueued = true; requestAnimationFrame(draw); }
  }
  function line(points, color, width, dash) {
    if (!points || points.length < 2) return;
    ctx.beginPath();
    points.forEach((p, i) => { const [x, y] = toScreen(p[0], p[1]); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash || []); ctx.stroke(); ctx.setLineDash([]);
  }
  function poly(points, fill, stroke) {
    ctx.beginPath();
    points.forEach(([px, py], i) => { const [x, y] = toScreen(px, py); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.closePath();
    if (fill) { ctx.fillStyle = fill; ctx.fill(); }
    if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = 1; ctx.stroke(); }
  }
  function currentStart() {
    if (S.drag && S.drag.kind === "start") return S.drag.pose;
    return S.scenario.start;
  }
  function currentGoal() {
    if (S.drag && S.drag.kind === "goal") return S.drag.pos;
    return [S.scenario.goal.x, S.scenario.goal.y];
  }
  function drawField() {
    const f = S.field;
    if (!f) return;
    const dx = f.xs.length > 1 ? f.xs[1] - f.xs[0] : 1, len = 0.42 * dx * view.scale;
    ctx.lineWidth = 1;
    for (let j = 0; j < f.ys.length; j++) {
      for (let i = 0; i < f.xs.length; i++) {
        const v = f.force[j][i];
        if (!v || v[0] === null || v[1] === null) continue;
        const m = Math.hypot(v[0], v[1]);
        if (!(m > 0)) continue;
        const [x, y] = toScreen(f.xs[i], f.ys[j]), ux = v[0] / m, uy = -v[1] / m;
        ctx.strokeStyle = f.free[j][i] ? "rgba(30,110,200,0.75)" : "rgba(200,60,60,0.35)";
        ctx.beginPath();
        ctx.moveTo(x - ux * len, y - uy * len); ctx.lineTo(x + ux * len, y + uy * len);
        ctx.lineTo(x + ux * len - (ux - uy * 0.5) * len * 0.5, y + uy * len - (uy + ux * 0.5) * len * 0.5);
        ctx.stroke();
      }
    }
  }
  function draw() {
    drawQueued = false;
    fit();
    ctx.setTransform(view.dpr || 1, 0, 0, view.dpr || 1, 0, 0);
    ctx.clearRect(0, 0, canvas.clientWidth, canvas.clientHeight);
    if (!S.scenario) return;
    const [x0, y0, x1, y1] = S.scenario.bounds;
    poly([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], "#fff", "#444");
    if ($("show-field").checked) drawField();
    // obstacles
    for (const o of S.obstacles) {
      const shown = S.drag && S.drag.kind === "obstacle" && S.drag.id === o.id ? S.drag.preview : o;
      ctx.beginPath(); pathShape(shown);
      ctx.fillStyle = o.id === S.selected ? "#e0913a" : "#8a8a8a"; ctx.fill("nonzero");
      ctx.strokeStyle = "#333"; ctx.lineWidth = 0.6; ctx.stroke();
    }
    if ($("show-priors").checked) for (const p of S.priors) line(p, "rgba(140,80,190,0.55)", 1.2, [5, 3]);
    const plan = S.plan;
    if (plan && plan.poses.length) {
      const current = plan.world_version >= S.worldVersion && plan.valid;
      const color = current ? "#1f5fbf" : plan.valid ? "#1f5fbf" : "#c0392b";
      if ($("show-cars").checked && S.scenario.vehicle) {
        const step = Math.max(1, Math.floor(plan.poses.length / 60));
        for (let i = 0; i < plan.poses.length; i += step) {
          const [x, y, th] = plan.poses[i];
          poly(carCorners(S.scenario.vehicle, x, y, th), null, "rgba(31,95,191,0.35)");
        }
      }
      line(plan.poses, color, current ? 3 : 2, current ? [] : [6, 4]);
      if (plan.status_location) {
        const [x, y] = toScreen(plan.status_location[0], plan.status_location[1]);
        ctx.beginPath(); ctx.arc(x, y, 6, 0, 2 * Math.PI); ctx.strokeStyle = "#c0392b"; ctx.lineWidth = 2; ctx.stroke();
      }
    }
    // goal
    const [gx, gy] = currentGoal(), tol = S.scenario.goal.tolerance || 2;
    {
      const [x, y] = toScreen(gx, gy);
      ctx.beginPath(); ctx.arc(x, y, Math.max(6, tol * view.scale), 0, 2 * Math.PI);
      ctx.fillStyle = "rgba(214,39,40,0.25)"; ctx.fill(); ctx.strokeStyle = "#d62728"; ctx.lineWidth = 2; ctx.stroke();
      ctx.beginPath(); ctx.arc(x, y, 3, 0, 2 * Math.PI); ctx.fillStyle = "#d62728"; ctx.fill();
    }
    // start: the car and a heading handle at its nose
    const [sx, sy, sth] = currentStart(), v = S.scenario.vehicle;
    poly(carCorners(v, sx, sy, sth), "rgba(44,160,44,0.85)", "#145214");
    const [hx, hy] = headingHandle(sx, sy, sth);
    ctx.beginPath(); ctx.arc(hx, hy, 5, 0, 2 * Math.PI); ctx.fillStyle = "#145214"; ctx.fill();
    drawCost();
    S.draws++;
    S.drawnPlan = plan;
    if (S.firstDrawMs === null && S.plan) S.firstDrawMs = performance.now();
    settlePending();
  }
  function headingHandle(x, y, th) {
    const v = S.scenario.vehicle, reach = Math.max(v.length - v.rear_overhang, 14 / view.scale);
    return toScreen(x + reach * Math.cos(th), y + reach * Math.sin(th));
  }
  function drawCost() {
    const w = costCanvas.width, h = costCanvas.height, pts = S.history.filter((p) => p[1] !== null);
    cctx.clearRect(0, 0, w, h);
    cctx.fillStyle = "#888"; cctx.font = "10px sans-serif";
    if (pts.length < 1) { cctx.fillText("no valid plan yet", 8, h / 2); return; }
    const t0 = pts[0][0], t1 = Math.max(pts[pts.length - 1][0], t0 + 1);
    let lo = Math.min(...pts.map((p) => p[1])), hi = Math.max(...pts.map((p) => p[1]));
    if (hi - lo < 1e-9) { hi += 0.5; lo -= 0.5; }
    const X = (t) => 30 + ((w - 36) * (t - t0)) / (t1 - t0), Y = (c) => h - 14 - ((h - 24) * (c - lo)) / (hi - lo);
    cctx.strokeStyle = "#1f5fbf"; cctx.lineWidth = 1.5; cctx.beginPath();
    pts.forEach((p, i) => (i ? cctx.lineTo(X(p[0]), Y(p[1])) : cctx.moveTo(X(p[0]), Y(p[1]))));
    cctx.stroke();
    cctx.fillText(hi.toFixed(3), 2, 12); cctx.fillText(lo.toFixed(3), 2, h - 14);
    cctx.fillText(`${(t1 - t0).toFixed(1)} s`, w - 40, h - 2);
  }

  // --- side panel ----------------------------------------------------------
  const fmt = (v) => (v === null || v === undefined ? "–" : typeof v === "number" ? +v.toFixed(3) : String(v));
  function panel() {
    if (S.scenario) {
      $("scenario-name").textContent = S.scenario.name;
      $("planner-name").textContent = S.scenario.planner;
    }
    $("world-version").textContent = S.worldVersion;
    $("bank-size").textContent = S.priors.length;
    const st = $("plan-status"), plan = S.plan;
    if (!plan) { st.textContent = "no plan yet"; st.className = "status"; }
    else {
      const stale = plan.world_version < S.worldVersion;
      st.textContent = `${plan.status}${stale ? " (made for v" + plan.world_version + ")" : ""}`;
      st.className = "status " + (plan.status === "reached" ? "reached" : plan.status === "replanning" ? "replanning" : "failed");
    }
    const m = (plan && plan.metrics) || {};
    const rows = [["cost", m.cost], ["length (m)", m.length], ["min clearance (m)", m.min_clearance],
      ["mean clearance (m)", m.mean_clearance], ["smoothness", m.smoothness], ["max curvature (1/m)", m.max_curvature],
      ["drivable", m.drivable], ["valid", m.valid], ["poses", plan ? plan.poses.length : null]];
    $("metrics").innerHTML = rows.map(([k, v]) => `<tr><td>${k}</td><td class="v">${fmt(v)}</td></tr>`).join("");
    const p = (S.frame && S.frame.progress) || {};
    const keys = ["generations", "evaluations", "bank size", "world updates", "time to first solution"];
    $("progress").innerHTML = keys.filter((k) => k in p)
      .map((k) => `<tr><td>${k}</td><td class="v">${fmt(p[k])}</td></tr>`).join("") +
      `<tr><td>running</td><td class="v">${S.frame ? S.frame.running : "–"}</td></tr>` +
      `<tr><td>latest slice</td><td class="v">${S.frame && S.frame.status ? S.frame.status : "–"}</td></tr>`;
    const lat = S.latencies.slice(-20).map((l) => l.ms).sort((a, b) => a - b);
    $("latency").textContent = lat.length ? `change -> plan on screen: median ${lat[lat.length >> 1].toFixed(0)} ms (last ${lat.length})` : "";
    $("delete").disabled = S.selected === null;
    $("selected").textContent = S.selected === null ? "" : `obstacle ${S.selected}`;
  }

  // --- data ----------------------------------------------------------------
  function apply(doc) {
    if (doc.scenario) S.scenario = doc.scenario;
    if (doc.obstacles) {
      S.obstacles = doc.obstacles;
      if (S.selected !== null && !S.obstacles.some((o) => o.id === S.selected)) S.selected = null;
    }
    if ("plan" in doc) S.plan = doc.plan;
    if (doc.priors) S.priors = doc.priors;
    if (doc.history) S.history = doc.history.slice();
    if (doc.cost) { S.history.push(doc.cost); if (S.history.length > 2000) S.history.shift(); }
    if (typeof doc.world_version === "number") S.worldVersion = doc.world_version;
    S.frame = doc;
    if (typeof doc.plan_seq === "number") S.planSeq = doc.plan_seq;
    if ($("show-field").checked && fieldStale()) loadField();
    panel();
    requestDraw();
  }
  function settlePending() {
    if (!S.plan || !S.pending.length) return;
    const now = performance.now();
    S.pending = S.pending.filter((c) => {
      if (c.version === null || S.plan.world_version < c.version || !S.plan.valid) return true;
      S.latencies.push({ kind: c.kind, version: c.version, ms: now - c.sent });
      return false;
    });
  }
  async function post(url, body, kind) {
    const change = { kind, sent: performance.now(), version: null };
    S.pending.push(change);
    let resp, doc;
    try {
      resp = await fetch(url, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
      doc = await resp.json();
    } catch (e) {
      S.pending.splice(S.pending.indexOf(change), 1);
      $("error").textContent = `${url}: ${e}`;
      return null;
    }
    if (!resp.ok) {
      S.pending.splice(S.pending.indexOf(change), 1);
      $("error").textContent = `${doc.field ? doc.field + ": " : ""}${doc.error}`;
      // Put back what the refused change had moved on the page.
      fetch("/api/state").then((r) => r.json()).then(apply).catch(() => {});
      return null;
    }
    $("error").textContent = "";
    change.version = doc.world_version;
    settlePending();
    return doc;
  }
  // The overlay is the field of the plan on screen: it is stale after a world change
  // and after a new plan (made with other weights).
  function fieldStale() { return S.fieldVersion !== S.worldVersion || S.fieldPlanSeq !== S.planSeq; }
  async function loadField() {
    if (S.fieldLoading) return;
    S.fieldLoading = true;
    try {
      const resp = await fetch("/api/field?n=48");
      if (resp.ok) {
        S.field = await resp.json();
        S.fieldVersion = S.field.world_version; S.fieldPlanSeq = S.field.plan_seq;
        const w = S.field.weights;
        $("field-weights").textContent = w ? `plan's weights: gamma ${fmt(w.directive)}, beta ${fmt(w.repulsive_min)}..${fmt(w.repulsive_max)}` : "default weights";
        requestDraw();
      }
    } finally { S.fieldLoading = false; }
    if ($("show-field").checked && fieldStale()) setTimeout(loadField, 200);
  }
  function connect() {
    const es = new EventSource("/api/stream");
    es.addEventListener("frame", (e) => {
      if (!S.connected) { S.connected = true; $("connection").textContent = "live"; $("connection").className = "badge live"; }
      apply(JSON.parse(e.data));
    });
    es.onerror = () => { S.connected = false; $("connection").textContent = "reconnecting"; $("connection").className = "badge lost"; };
  }

  // --- interaction ---------------------------------------------------------
  function eventWorld(e) {
    const r = canvas.getBoundingClientRect();
    return { px: e.clientX - r.left, py: e.clientY - r.top, w: toWorld(e.clientX - r.left, e.clientY - r.top) };
  }
  function pick(px, py, w) {
    const [sx, sy, sth] = S.scenario.start;
    const [hx, hy] = headingHandle(sx, sy, sth);
    if (Math.hypot(px - hx, py - hy) <= 8) return { kind: "heading" };
    const [gx, gy] = toScreen(S.scenario.goal.x, S.scenario.goal.y);
    if (Math.hypot(px - gx, py - gy) <= Math.max(8, (S.scenario.goal.tolerance || 2) * view.scale)) return { kind: "goal" };
    if (inPolygon(carCorners(S.scenario.vehicle, sx, sy, sth), w[0], w[1])) return { kind: "start" };
    for (let i = S.obstacles.length - 1; i >= 0; i--) if (hits(S.obstacles[i], w[0], w[1])) return { kind: "obstacle", o: S.obstacles[i] };
    return null;
  }
  canvas.addEventListener("mousedown", (e) => {
    if (!S.scenario || e.button !== 0) return;
    const { px, py, w } = eventWorld(e);
    if (S.mode === "add") {
      const r = Math.min(50, Math.max(0.5, parseFloat($("radius").value) || 4));
      post("/api/update", { action: "add", type: "circle", center: [w[0], w[1]], radius: r }, "add");
      return;
    }
    const hit = pick(px, py, w);
    if (!hit) { S.selected = null; panel(); requestDraw(); return; }
    const [sx, sy, sth] = S.scenario.start;
    if (hit.kind === "goal") S.drag = { kind: "goal", pos: [S.scenario.goal.x, S.scenario.goal.y], from: w, moved: false };
    else if (hit.kind === "start") S.drag = { kind: "start", pose: [sx, sy, sth], from: w, moved: false };
    else if (hit.kind === "heading") S.drag = { kind: "start", pose: [sx, sy, sth], turn: true, from: w, moved: false };
    else {
      S.selected = hit.o.id;
      S.drag = { kind: "obstacle", id: hit.o.id, o: hit.o, preview: hit.o, from: w, moved: false };
    }
    panel(); requestDraw();
  });
  window.addEventListener("mousemove", (e) => {
    if (!S.drag) return;
    const { w } = eventWorld(e), d = S.drag, dx = w[0] - d.from[0], dy = w[1] - d.from[1];
    d.moved = d.moved || Math.hypot(dx, dy) * view.scale > 2;
    if (d.kind === "goal") d.pos = [S.scenario.goal.x + dx, S.scenario.goal.y + dy];
    else if (d.kind === "start" && d.turn) {
      const [sx, sy] = S.scenario.start;
      d.pose = [sx, sy, Math.atan2(w[1] - sy, w[0] - sx)];
    } else if (d.kind === "start") d.pose = [S.scenario.start[0] + dx, S.scenario.start[1] + dy, S.scenario.start[2]];
    else d.preview = Object.assign(translated(d.o, dx, dy), { id: d.id });
    requestDraw();
  });
  window.addEventListener("mouseup", (e) => {
    const d = S.drag;
    if (!d) return;
    S.drag = null;
    if (!d.moved) { requestDraw(); return; }
    const { w } = eventWorld(e), dx = w[0] - d.from[0], dy = w[1] - d.from[1];
    if (d.kind === "goal") {
      S.scenario.goal = Object.assign({}, S.scenario.goal, { x: d.pos[0], y: d.pos[1] });
      post("/api/task", { goal: d.pos }, "goal");
    } else if (d.kind === "start") {
      S.scenario.start = d.pose;
      post("/api/task", { start: d.pose }, "start");
    } else {
      const moved = translated(d.o, dx, dy);
      S.obstacles = S.obstacles.map((o) => (o.id === d.id ? Object.assign({ id: d.id }, moved) : o));
      post("/api/update", Object.assign({ action: "move", id: d.id }, moved), "move");
    }
    requestDraw();
  });
  function removeSelected() {
    if (S.selected === null) return;
    const id = S.selected;
    S.selected = null;
    S.obstacles = S.obstacles.filter((o) => o.id !== id);
    post("/api/update", { action: "remove", id }, "remove");
    panel(); requestDraw();
  }
  canvas.addEventListener("dblclick", (e) => {
    const { px, py, w } = eventWorld(e), hit = pick(px, py, w);
    if (hit && hit.kind === "obstacle") { S.selected = hit.o.id; removeSelected(); }
  });
  window.addEventListener("keydown", (e) => {
    if ((e.key === "Delete" || e.key === "Backspace") && e.target.tagName !== "INPUT") removeSelected();
  });
  $("delete").addEventListener("click", removeSelected);
  const setMode = (m) => {
    S.mode = m;
    $("mode-move").classList.toggle("active", m === "move"); $("mode-add").classList.toggle("active", m === "add");
  };
  $("mode-move").addEventListener("click", () => setMode("move"));
  $("mode-add").addEventListener("click", () => setMode("add"));
  $("show-field").addEventListener("change", () => { if ($("show-field").checked) loadField(); requestDraw(); });
  $("show-priors").addEventListener("change", requestDraw);
  $("show-cars").addEventListener("change", requestDraw);
  window.addEventListener("resize", requestDraw);

  fetch("/api/state").then((r) => r.json()).then((doc) => { apply(doc); connect(); })
    .catch((e) => { $("error").textContent = `/api/state: ${e}`; connect(); });

  // For scripts and tests: the state and the transforms.
  return { state: S, toScreen: (x, y) => { fit(); return toScreen(x, y); }, toWorld, setMode };
})();
window.apapfViewer = viewer;
