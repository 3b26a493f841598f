// naomi — the therapist's page. Plain JavaScript, no build step.
// Live state comes over one websocket (/ws); every change is a POST with X-Naomi-Token.
"use strict";

const SECRET = document.querySelector('meta[name="naomi-secret"]').content;
const $ = (id) => document.getElementById(id);

// what tests and the benchmark read: pose updates drawn, e-stop clicks (epoch ms)
const probe = { poses: 0, lives: 0, estops: [], live: null, online: null };
window.__naomi = probe;

let info = null;
let live = null;
let pose = null;
let drawPending = false;
let movements = [];
let children = { available: false, children: [] };

// ------------------------------------------------------------------ requests

async function post(path, body, raw) {
  const headers = { "X-Naomi-Token": SECRET };
  let payload;
  if (raw) {
    headers["Content-Type"] = "application/octet-stream";
    payload = raw;
  } else {
    headers["Content-Type"] = "application/json";
    payload = JSON.stringify(body || {});
  }
  const r = await fetch(path, { method: "POST", headers, body: payload, credentials: "same-origin" });
  let data = {};
  try { data = await r.json(); } catch (e) { /* no body */ }
  if (!r.ok) throw new Error(data.error || `${r.status} ${r.statusText}`);
  return data;
}

async function get(path) {
  const r = await fetch(path, { credentials: "same-origin" });
  let data = {};
  try { data = await r.json(); } catch (e) { /* no body */ }
  if (!r.ok) throw new Error(data.error || `${r.status} ${r.statusText}`);
  return data;
}

let toastTimer = null;
function toast(text, bad) {
  const t = $("toast");
  t.textContent = text;
  t.className = bad ? "toast bad" : "toast";
  t.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { t.hidden = true; }, bad ? 6000 : 3000);
}

const spoken = (name) => String(name || "").replace(/_/g, " ");
const clock = (t) => new Date(t * 1000).toLocaleTimeString([], { hour: "2-digit", minute: "2-digit", second: "2-digit" });
const day = (t) => new Date(t * 1000).toLocaleString([], { dateStyle: "medium", timeStyle: "short" });
function el(tag, attrs, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "class") e.className = v; else if (k === "text") e.textContent = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v); else e.setAttribute(k, v);
  }
  for (const kid of kids) if (kid != null) e.append(kid);
  return e;
}

// ------------------------------------------------------------------ the stop button

let lastStop = 0;
async function estop(how) {
  const now = performance.timeOrigin + performance.now();
  if (now - lastStop < 250) return;  // pointerdown and click of one press
  lastStop = now;
  probe.estops.push(now);
  $("estop").classList.add("pressed");
  setTimeout(() => $("estop").classList.remove("pressed"), 200);
  try {
    await post("/api/estop", { how });
  } catch (e) {
    toast(`The stop was NOT sent: ${e.message}`, true);
  }
}

function setupSafety() {
  const b = $("estop");
  b.addEventListener("pointerdown", () => estop("pointer"));
  b.addEventListener("click", () => estop("click"));
  document.addEventListener("keydown", (ev) => {
    const typing = ["INPUT", "TEXTAREA", "SELECT"].includes(document.activeElement?.tagName);
    if (ev.key === "Escape" || (ev.key === " " && !typing)) {
      ev.preventDefault();
      if (!$("dialog").open) estop("key");
    }
  });
  $("resume").addEventListener("click", () => command("resume"));
}

// ------------------------------------------------------------------ commands

async function command(intent, argument) {
  try {
    const r = await post("/api/say", { intent, argument });
    toast(`Sent: “${r.text}”`);
  } catch (e) {
    toast(e.message, true);
  }
}

function setupCommands() {
  const box = $("commands");
  box.textContent = "";
  for (const c of info.commands) {
    if (c.needs) continue;  // those have their own row below
    box.append(el("button", { type: "button", class: "cmd", "data-intent": c.intent, text: c.label,
      onclick: () => command(c.intent) }));
  }
  $("show-button").addEventListener("click", () => {
    const name = $("show-select").value;
    if (name) command("show", name); else toast("Choose a movement first", true);
  });
  const nameIt = () => {
    const name = $("name-input").value.trim();
    if (name) command("name", name); else toast("Type a name first", true);
  };
  $("name-button").addEventListener("click", nameIt);
  $("name-input").addEventListener("keydown", (ev) => { if (ev.key === "Enter") nameIt(); });
}

// ------------------------------------------------------------------ the live view

function renderLive() {
  const L = live;
  probe.live = L;
  if (probe.online !== L.online && !drawPending) { drawPending = true; requestAnimationFrame(draw); }
  probe.online = L.online;
  const conn = $("conn");
  conn.textContent = L.online ? "Connected" : "Robot offline — reconnecting…";
  conn.className = L.online ? "pill online" : "pill offline";
  const card = $("state-card");
  card.classList.toggle("stopped", L.online && (L.estop || L.state === "stopped"));
  card.classList.toggle("offline", !L.online);
  $("state-title").textContent = L.title;
  $("state-hint").textContent = L.hint;
  card.dataset.state = L.state;
  $("said").textContent = L.said ? `“${L.said.text}”` : "—";
  $("recognition").textContent = L.recognition ? L.recognition.text : "—";
  $("heard").textContent = L.heard
    ? `“${L.heard.text}”${L.heard.handled ? "" : " (nothing to do now)"}` : "—";
  $("game").hidden = $("game-label").hidden = !L.game;
  if (L.game) $("game").textContent = L.game.text;
  const suggested = new Set(L.suggested || []);
  for (const b of document.querySelectorAll(".cmd")) {
    b.disabled = !L.online;
    b.classList.toggle("suggested", suggested.has(b.dataset.intent));
  }
  const resume = $("resume");
  resume.disabled = !L.online;
  resume.classList.toggle("wanted", L.online && (L.estop || L.state === "stopped"));
  // the log
  const log = $("log");
  log.textContent = "";
  for (const line of L.log || []) {
    log.append(el("li", { class: `kind-${line.kind}` }, el("time", { text: clock(line.t) }), el("span", { text: line.text })));
  }
  if (!(L.log || []).length) log.append(el("li", { class: "empty", text: L.online ? "Nothing yet." : "Nothing while the robot is offline." }));
  // the session
  $("session-info").textContent = L.session != null ? `session ${L.session}` : "";
  if (L.child !== undefined) syncChildSelect();
  if (JSON.stringify(L.movements) !== JSON.stringify(movements)) {
    movements = L.movements || [];
    fillMovementSelect();
    if (!$("tab-library").hidden) renderLibrary();
  }
}

function fillMovementSelect() {
  const sel = $("show-select");
  const keep = sel.value;
  sel.textContent = "";
  if (!movements.length) sel.append(el("option", { value: "", text: "(no movements)" }));
  for (const m of movements) sel.append(el("option", { value: m, text: spoken(m) }));
  if (movements.includes(keep)) sel.value = keep;
}

// ------------------------------------------------------------------ figures

const scales = { child: null, robot: null };
const ROBOT_SPAN = 0.62;  // NAO: feet to the top of the head, m

function drawFigure(ctx, fig, x0, w, h, which) {
  const pad = 24;
  if (!fig) {
    ctx.save();
    ctx.strokeStyle = "#aab4bf"; ctx.setLineDash([10, 8]); ctx.lineWidth = 3;
    ctx.strokeRect(x0 + pad, pad, w - 2 * pad, h - 2 * pad);
    ctx.setLineDash([]);
    ctx.fillStyle = "#5a6676"; ctx.font = "600 22px system-ui, 'DejaVu Sans', sans-serif";
    ctx.textAlign = "center";
    const offline = live && !live.online;
    ctx.fillText(offline ? "No data (offline)" : which === "child" ? "Nobody in view" : "No robot pose",
      x0 + w / 2, h / 2);
    ctx.restore();
    return;
  }
  // a steady scale: from the body's height (head and feet), eased between frames
  const ys = ["head", "left_foot", "right_foot", "neck", "torso"].filter((k) => fig[k]).map((k) => fig[k][1]);
  // room above the head for hands raised over it (a child's reach is ~0.35 of the
  // body's height above the head, NAO's ~0.15 m), so the figure never leaves the frame
  const body = which === "robot" ? ROBOT_SPAN : Math.max(0.5, Math.max(...ys) - Math.min(...ys));
  const above = which === "robot" ? 0.15 : 0.35 * body;
  const span = body + above + 0.04 * body;
  const target = (h - 2 * pad) / span;
  const s = scales[which] = scales[which] ? scales[which] * 0.9 + target * 0.1 : target;
  const top = Math.max(...ys) + above;
  const X = (p) => x0 + w / 2 + p[0] * s;
  const Y = (p) => pad + (top - p[1]) * s;
  const colour = (a, b) => (a.startsWith("left") || b.startsWith("left_")) && !a.startsWith("right") ? "#d96f00"
    : (a.startsWith("right") || b.startsWith("right_")) && !a.startsWith("left") ? "#1f68c9" : "#3b4756";
  ctx.lineCap = "round";
  ctx.lineWidth = which === "robot" ? 12 : 9;
  for (const [a, b] of info.bones) {
    if (!fig[a] || !fig[b]) continue;
    ctx.strokeStyle = a === "left_hip" && b === "right_hip" ? "#3b4756" : colour(a, b);
    ctx.beginPath(); ctx.moveTo(X(fig[a]), Y(fig[a])); ctx.lineTo(X(fig[b]), Y(fig[b])); ctx.stroke();
  }
  for (const [k, p] of Object.entries(fig)) {
    if (k === "head") continue;
    ctx.fillStyle = k.startsWith("left") ? "#a85500" : k.startsWith("right") ? "#174f99" : "#26303c";
    ctx.beginPath(); ctx.arc(X(p), Y(p), which === "robot" ? 7 : 6, 0, 2 * Math.PI); ctx.fill();
  }
  if (fig.head) {
    const r = (which === "robot" ? 0.055 : 0.1) * s;
    ctx.fillStyle = "#ffffff"; ctx.strokeStyle = "#3b4756"; ctx.lineWidth = 5;
    ctx.beginPath(); ctx.arc(X(fig.head), Y(fig.head), Math.max(10, r), 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  }
}

function draw() {
  drawPending = false;
  const c = $("figures");
  const ctx = c.getContext("2d");
  ctx.clearRect(0, 0, c.width, c.height);
  ctx.strokeStyle = "#d5dbe2"; ctx.lineWidth = 2;
  ctx.beginPath(); ctx.moveTo(c.width / 2, 16); ctx.lineTo(c.width / 2, c.height - 16); ctx.stroke();
  const w = c.width / 2;
  const shown = live && !live.online ? null : pose;  // offline: no stale figures
  drawFigure(ctx, shown && shown.child, 0, w, c.height, "child");
  drawFigure(ctx, shown && shown.robot, w, w, c.height, "robot");
  probe.poses += 1;
}

// ------------------------------------------------------------------ the websocket

let ws = null;
function connect() {
  ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  ws.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.type === "live") { live = msg; probe.lives += 1; renderLive(); }
    else if (msg.type === "pose") {
      pose = msg;
      if (!drawPending) { drawPending = true; requestAnimationFrame(draw); }
    }
  };
  ws.onclose = () => {
    if (live) { live = { ...live, online: false, title: "Page disconnected", hint: "The page lost its server: its STOP button cannot reach the robot now. Reconnecting…", state: "offline", suggested: [] }; renderLive(); }
    setTimeout(connect, 1000);
  };
}

// ------------------------------------------------------------------ the library

const previews = new Map();  // name → object URL
let previewQueue = [];
let previewBusy = 0;

function loadPreview(name, box) {
  if (!info.previews) { box.textContent = "no preview"; return; }
  if (previews.has(name)) { box.textContent = ""; box.append(el("img", { src: previews.get(name), alt: `the robot doing ${spoken(name)}` })); return; }
  box.textContent = "preparing preview…";
  previewQueue.push([name, box]);
  pumpPreviews();
}

async function pumpPreviews() {
  while (previewBusy < 2 && previewQueue.length) {
    const [name, box] = previewQueue.shift();
    previewBusy += 1;
    (async () => {
      try {
        const r = await fetch(`/api/movements/${encodeURIComponent(name)}/preview.gif`, { credentials: "same-origin" });
        if (r.status === 202) { setTimeout(() => { previewQueue.push([name, box]); pumpPreviews(); }, 2000); return; }
        if (!r.ok) { box.textContent = "no preview"; return; }
        const url = URL.createObjectURL(await r.blob());
        previews.set(name, url);
        if (box.isConnected) { box.textContent = ""; box.append(el("img", { src: url, alt: `the robot doing ${spoken(name)}` })); }
      } catch (e) { box.textContent = "no preview"; }
      finally { previewBusy -= 1; pumpPreviews(); }
    })();
  }
}

function ask(text, withInput, okText, danger) {
  return new Promise((resolve) => {
    const d = $("dialog");
    $("dialog-text").textContent = text;
    const input = $("dialog-input");
    input.hidden = !withInput;
    input.value = typeof withInput === "string" ? withInput : "";
    const ok = $("dialog-ok");
    ok.textContent = okText || "OK";
    ok.className = danger ? "danger" : "";
    d.onclose = () => resolve(d.returnValue === "ok" ? (withInput ? input.value.trim() : true) : null);
    d.returnValue = "";
    d.showModal();
    if (withInput) { input.focus(); input.select(); }
  });
}

function renderLibrary() {
  const list = $("library");
  list.textContent = "";
  if (!movements.length) {
    list.append(el("li", { class: "movement" }, el("div", { class: "title", text: live && live.online ? "No movements yet" : "Robot offline" })));
    return;
  }
  for (const name of movements) {
    const box = el("div", { class: "preview" });
    const card = el("li", { class: "movement", "data-movement": name },
      box,
      el("div", { class: "title", text: spoken(name) }),
      el("div", { class: "card-buttons" },
        el("button", { type: "button", text: "Show me", onclick: () => command("show", name) }),
        el("button", { type: "button", class: "secondary", text: "Rename", onclick: () => rename(name) }),
        el("a", { class: "button secondary", href: `/api/movements/${encodeURIComponent(name)}/export`, download: `${name}.naomi.zip`, text: "Export" }),
        el("button", { type: "button", class: "danger", text: "Delete", onclick: () => remove(name) })));
    list.append(card);
    loadPreview(name, box);
  }
}

async function rename(name) {
  const next = await ask(`New name for “${spoken(name)}”:`, spoken(name), "Rename");
  if (!next || next === spoken(name)) return;
  try {
    const r = await post("/api/movements/rename", { old: name, new: next });
    if (previews.has(name)) previews.set(r.movement, previews.get(name));
    toast(`Renamed to “${spoken(r.movement)}”`);
  } catch (e) { toast(e.message, true); }
}

async function remove(name) {
  const sure = await ask(`Delete “${spoken(name)}”? The robot will forget it. This cannot be undone.`, false, "Delete", true);
  if (!sure) return;
  try {
    await post("/api/movements/delete", { name });
    toast(`Deleted “${spoken(name)}”`);
  } catch (e) { toast(e.message, true); }
}

function setupImport() {
  $("import-file").addEventListener("change", async (ev) => {
    const file = ev.target.files[0];
    ev.target.value = "";
    if (!file) return;
    const params = new URLSearchParams();
    const as = $("import-name").value.trim();
    if (as) params.set("name", as);
    if ($("import-replace").checked) params.set("replace", "true");
    try {
      const r = await post(`/api/movements/import?${params}`, null, await file.arrayBuffer());
      toast(`Imported “${spoken(r.imported)}”`);
    } catch (e) { toast(e.message, true); }
  });
}

// ------------------------------------------------------------------ children and sessions

async function loadChildren() {
  try { children = await get("/api/children"); } catch (e) { children = { available: false, reason: e.message }; }
  syncChildSelect();
  renderChildren();
}

function syncChildSelect(force) {
  const sel = $("child-select");
  const current = live ? live.child : null;
  const ids = (children.children || []).map((c) => c.id);
  const want = JSON.stringify([current, ids, children.available]);
  if (sel.dataset.shown === want && !force) return;
  sel.dataset.shown = want;
  sel.textContent = "";
  if (!children.available) {
    sel.append(el("option", { value: "", text: current || "not available" }));
    sel.disabled = true;
    sel.title = children.reason || "this robot does not keep children and sessions";
    return;
  }
  sel.disabled = false;
  sel.title = "";
  sel.append(el("option", { value: "", text: ids.length ? "— choose —" : "no children yet" }));
  for (const c of children.children) sel.append(el("option", { value: c.id, text: c.display_name || c.id }));
  if (current && !ids.includes(current)) sel.append(el("option", { value: current, text: current }));
  sel.value = current || "";
}

async function chooseChild(id) {
  if (!id) return;
  try {
    const r = await post("/api/children/select", { child: id });
    toast(r.session != null ? `Session ${r.session} for ${id} started` : `Session for ${id} started`);
    loadChildren();
  } catch (e) { toast(e.message, true); syncChildSelect(true); }
}

function renderChildren() {
  const missing = $("children-missing");
  const area = $("children-area");
  if (!children.available) {
    missing.hidden = false;
    area.hidden = true;
    missing.textContent = `Children and sessions: ${children.reason || "not available from this daemon"}. The robot plays without them.`;
    return;
  }
  missing.hidden = true;
  area.hidden = false;
  const body = $("children");
  body.textContent = "";
  if (!children.children.length) body.append(el("tr", {}, el("td", { class: "empty", colspan: "5", text: "No children yet: add one below." })));
  for (const c of children.children) {
    body.append(el("tr", { "data-child": c.id },
      el("td", { text: c.display_name || "—" }), el("td", { text: c.id }), el("td", { text: String(c.sessions) }),
      el("td", { text: c.last_session ? day(c.last_session) : "—" }),
      el("td", {},
        el("button", { type: "button", text: "Choose", onclick: () => chooseChild(c.id) }), " ",
        el("button", { type: "button", class: "secondary", text: "Sessions", onclick: () => loadSessions(c.id) }), " ",
        el("a", { class: "button secondary", href: `/report/${encodeURIComponent(c.id)}`, target: "_blank", rel: "noopener", text: "Report" }))));
  }
}

async function loadSessions(child) {
  $("sessions-of").textContent = child ? `of ${child}` : "";
  const body = $("sessions");
  body.textContent = "";
  let r;
  try { r = await get(child ? `/api/sessions?child=${encodeURIComponent(child)}` : "/api/sessions"); }
  catch (e) { r = { available: false, reason: e.message }; }
  if (!r.available) { body.append(el("tr", {}, el("td", { class: "empty", colspan: "9", text: r.reason }))); return; }
  if (!r.sessions.length) body.append(el("tr", {}, el("td", { class: "empty", colspan: "9", text: "No sessions yet." })));
  for (const s of r.sessions) {
    const mins = s.ended ? `${Math.round((s.ended - s.started) / 60)} min` : "running";
    body.append(el("tr", {},
      el("td", { text: day(s.started) }), el("td", { text: mins }), el("td", { text: s.child || "—" }),
      el("td", { text: String(s.recognised) }), el("td", { text: String(s.asked) }), el("td", { text: String(s.taught) }),
      el("td", { text: String(s.reproduced) }), el("td", { text: String(s.games) }),
      el("td", {}, el("button", { type: "button", class: "secondary", text: "Details", onclick: () => showSession(s.id) }))));
  }
}

// a session's measures in words and tables (the daemon's nested JSON, whatever it holds)
const LABELS = { rom: "range of motion", bone_cv: "bone length variation", copy_me_scores: "copy me scores" };
const words = (k) => LABELS[k] || String(k).replace(/_/g, " ");
const UNIT = /deg|seconds|share|score/;
function number(key, v) {
  const k = String(key);
  const r = Math.abs(v) >= 100 ? Math.round(v) : Math.round(v * 10) / 10;
  if (k === "deg" || k.endsWith("_deg")) return `${r}°`;
  if (k.includes("seconds") || k === "seconds") return `${r} s`;
  if (k.includes("share") || k.includes("score")) return v <= 1 ? `${Math.round(v * 100)} %` : String(r);
  return String(r);
}
function shown(key, v) {
  if (v === null || v === undefined) return "—";
  if (typeof v === "number") return number(key, v);
  if (typeof v === "boolean") return v ? "yes" : "no";
  if (typeof v !== "object") return words(v);
  if (Array.isArray(v) && !v.length) return "—";
  if (!Array.isArray(v) && !Object.keys(v).length) return "—";
  // {deg, seconds, reliability}: "106° (18 s, good)"
  if (!Array.isArray(v) && typeof v.deg === "number") {
    const more = [v.seconds != null ? number("seconds", v.seconds) : null, v.reliability ? words(v.reliability) : null].filter(Boolean);
    return `${number("deg", v.deg)}${more.length ? ` (${more.join(", ")})` : ""}`;
  }
  return null;  // a structure: see measureNode
}
function measureNode(key, v) {
  const text = shown(key, v);
  if (text !== null) return document.createTextNode(text);
  if (Array.isArray(v)) {
    if (v.every((x) => typeof x !== "object" || x === null)) return document.createTextNode(v.map((x) => shown(key, x)).join(", "));
    const cols = [...new Set(v.flatMap((x) => Object.keys(x || {})))];
    return el("table", { class: "table small" },
      el("thead", {}, el("tr", {}, ...cols.map((c) => el("th", { text: words(c) })))),
      el("tbody", {}, ...v.map((x) => el("tr", {}, ...cols.map((c) => el("td", {}, measureNode(c, (x || {})[c])))))));
  }
  const entries = Object.entries(v);
  // {left: {...}, right: {...}}: one column per arm
  if (entries.length && entries.every(([k]) => k === "left" || k === "right") && entries.every(([, x]) => x && typeof x === "object")) {
    const arms = entries.map(([k]) => k);
    const rows = [...new Set(entries.flatMap(([, x]) => Object.keys(x)))];
    return el("table", { class: "table small" },
      el("thead", {}, el("tr", {}, el("th", { text: "" }), ...arms.map((a) => el("th", { text: `${a} arm` })))),
      el("tbody", {}, ...rows.map((r) => el("tr", {}, el("th", { text: words(r) }),
        ...arms.map((a) => el("td", {}, measureNode(r, v[a][r])))))));
  }
  const dl = el("dl");
  // asymmetry (left minus right, per measure) is in degrees like the measures
  // a plain number takes its unit from its own key, else from its parent's ("seconds
  // moving by arm" → left: 28.7 s); asymmetry (left minus right) is in degrees
  const unit = (k, x) => typeof x !== "number" || UNIT.test(k) ? k : key === "asymmetry" ? "deg" : key;
  for (const [k, x] of entries) dl.append(el("dt", { text: words(k) }), el("dd", {}, measureNode(unit(k, x), x)));
  return dl;
}

async function showSession(id) {
  const box = $("session-detail");
  box.hidden = false;
  box.textContent = "…";
  try {
    const d = await get(`/api/sessions/${id}`);
    const measures = { ...(d.measures || {}) };
    const note = typeof measures.note === "string" ? measures.note : null;
    delete measures.note;
    if ((d.game_scores || []).length) measures.copy_me_scores = d.game_scores;
    box.textContent = "";
    box.append(el("h3", { text: `Session ${id}` }));
    if (note) box.append(el("p", { class: "note", text: note }));
    box.append(measureNode("measures", measures));
  } catch (e) { box.textContent = e.message; }
}

function setupChildren() {
  $("child-select").addEventListener("change", (ev) => chooseChild(ev.target.value));
  $("add-child").addEventListener("submit", async (ev) => {
    ev.preventDefault();
    const form = new FormData(ev.target);
    const body = Object.fromEntries([...form.entries()].filter(([, v]) => v !== ""));
    if (body.birth_year) body.birth_year = Number(body.birth_year);
    try { await post("/api/children/add", body); toast(`Added ${body.id}`); ev.target.reset(); loadChildren(); }
    catch (e) { toast(e.message, true); }
  });
}

// ------------------------------------------------------------------ tabs, start

function setupTabs() {
  for (const tab of document.querySelectorAll(".tab")) {
    tab.addEventListener("click", () => {
      for (const t of document.querySelectorAll(".tab")) { t.classList.toggle("active", t === tab); t.setAttribute("aria-selected", t === tab); }
      for (const page of document.querySelectorAll(".tabpage")) page.hidden = page.id !== `tab-${tab.dataset.tab}`;
      if (tab.dataset.tab === "library") renderLibrary();
      if (tab.dataset.tab === "children") { loadChildren(); loadSessions(null); }
    });
  }
}

async function start() {
  setupSafety();
  setupTabs();
  info = await get("/api/info");
  $("robot-id").textContent = info.robot_id;
  $("child-view").textContent = info.mirror ? "(as in a mirror)" : "(as the camera sees)";
  setupCommands();
  setupImport();
  setupChildren();
  fillMovementSelect();
  draw();
  probe.poses = 0;
  connect();
  loadChildren();
  setInterval(loadChildren, 15000);
}

start();
