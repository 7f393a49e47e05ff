"""The style editor's page (HTML, CSS and script in one string; no outside resources).

Everything shown that comes from files (preset names, reasons, paths) is
put into the page with ``textContent``, never as HTML.
"""

PAGE = r"""<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>__TITLE__</title>
<style>
 body { font: 14px system-ui, sans-serif; margin: 0; display: flex; height: 100vh; color: #222; }
 #side { width: 330px; padding: 14px; overflow-y: auto; background: #f4f4f2; border-right: 1px solid #ccc; }
 #main { flex: 1; display: flex; flex-direction: column; align-items: center; padding: 10px; }
 h1 { font-size: 17px; margin: 0 0 6px 0; }
 h2 { font-size: 15px; margin: 18px 0 4px 0; border-top: 1px solid #ccc; padding-top: 10px; }
 select { font-size: 14px; }
 .preset { margin: 10px 0; }
 .preset label { display: flex; justify-content: space-between; }
 .preset input[type=range] { width: 100%; }
 .preset.disabled { color: #999; }
 .note { font-size: 12px; color: #666; }
 canvas { background: #fff; border: 1px solid #bbb; }
 #controls { margin: 8px; display: flex; gap: 10px; align-items: center; }
 button { font-size: 14px; padding: 5px 12px; }
 #status { margin-top: 10px; min-height: 1.4em; }
 .error { color: #b00; }
</style>
</head>
<body>
<div id="side">
 <h1>Style editor</h1>
 <div class="note" id="walk"></div>
 <div id="presets"></div>
 <div class="preset"><label><span>strength</span><span id="strength-value">1.00</span></label>
  <input type="range" id="strength" min="0" max="2" step="0.01" value="1"></div>
 <h2>Procedural (Lehtonen &amp; Takala)</h2>
 <div class="note">Applied in the paper's order: paths (feet repaired), timing, the presets above, posture last.</div>
 <div class="preset"><label for="recipe">recipe</label>
  <select id="recipe"><option value="">custom</option></select>
  <div class="note" id="recipe-note"></div></div>
 <div class="preset"><label><span>motion paths (short .. long)</span><span id="paths-value">1.00</span></label>
  <input type="range" id="paths" min="0.25" max="1.5" step="0.05" value="1"></div>
 <div class="preset"><label for="timing"><span>timing</span>
  <select id="timing"></select></label>
  <label><span>amount</span><span id="amount-value">1.00</span></label>
  <input type="range" id="amount" min="0" max="2" step="0.05" value="1"></div>
 <div id="postures"></div>
 <button id="write">Write BVH</button>
 <div class="note" id="output"></div>
 <div id="status"></div>
</div>
<div id="main">
 <canvas id="view" width="760" height="520" data-version="0"></canvas>
 <div id="controls">
  <button id="play">Pause</button>
  <select id="camera" title="Camera"><option value="side">side view</option>
   <option value="3d">3D (drag to turn)</option></select>
  <input type="range" id="frame" min="0" max="0" value="0" style="width: 420px">
  <span id="frame-label" class="note"></span>
 </div>
 <div class="note">In place (the walk's travel removed): black the styled walk, grey the walk as loaded;
 side view or 3D (drag to turn).</div>
</div>
<script>
"use strict";
const TOKEN = __TOKEN__;
const weights = {};
let view = null, base = null, frame = 0, playing = true, version = 0, pending = null, last = 0, writes = 0;
const canvas = document.getElementById("view"), ctx = canvas.getContext("2d");
const statusEl = document.getElementById("status");

function api(path, body) {
  const opts = {headers: {"X-Videoloop-Token": TOKEN, "Content-Type": "application/json"}};
  if (body !== undefined) { opts.method = "POST"; opts.body = JSON.stringify(body); }
  return fetch(path, opts).then(r => r.json().then(j => { if (!r.ok) throw new Error(j.error || r.statusText); return j; }));
}
function say(text, isError) { statusEl.textContent = text; statusEl.className = isError ? "error" : ""; }
function request() {
  const w = {}; const s = parseFloat(document.getElementById("strength").value);
  for (const k in weights) { if (weights[k] !== 0) w[k] = weights[k] * s; }
  return w;
}
const postures = {};
function procedural() {
  const p = {paths: parseFloat(document.getElementById("paths").value),
             timing: document.getElementById("timing").value,
             amount: parseFloat(document.getElementById("amount").value), postures: {}};
  for (const k in postures) { if (postures[k] !== 0) p.postures[k] = postures[k]; }
  return p;
}
function body() { return {weights: request(), procedural: procedural()}; }
function preview() {
  if (pending) clearTimeout(pending);
  pending = setTimeout(() => {
    pending = null;
    const sent = JSON.stringify(body());
    api("/api/preview", JSON.parse(sent)).then(v => {
      if (JSON.stringify(body()) !== sent) return;  // a newer request is on its way
      view = v; if (!base) base = v;
      const f = document.getElementById("frame"); f.max = v.n_frames - 1;
      frame = Math.min(frame, v.n_frames - 1);
      version += 1; draw(); canvas.dataset.version = String(version);
      say("");
    }).catch(e => say(e.message, true));
  }, 120);
}
let camera = "side", yaw = 35, pitch = 15, dragging = null;
function project(p) {  // p: [left, up, forward] in leg lengths -> [x, y] on the canvas
  const s = canvas.height * 0.36;
  if (camera === "side") return [canvas.width / 2 + p[2] * s, canvas.height - 40 - p[1] * s];
  const a = yaw * Math.PI / 180, b = pitch * Math.PI / 180;
  const x = p[2] * Math.cos(a) - p[0] * Math.sin(a), z = p[2] * Math.sin(a) + p[0] * Math.cos(a);
  const y = p[1] - 0.8, y2 = y * Math.cos(b) - z * Math.sin(b), z2 = y * Math.sin(b) + z * Math.cos(b);
  const k = 5 / (5 - z2);
  return [canvas.width / 2 + x * k * s, canvas.height * 0.55 - y2 * k * s];
}
function points(v, i) {
  if (camera === "side") return v.frames[Math.min(i, v.frames.length - 1)].map(q => [0, q[1], q[0]]);
  return v.frames3d[Math.min(i, v.frames3d.length - 1)];
}
function drawSkeleton(v, i, colour, width) {
  const F = points(v, i).map(project);
  ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.lineCap = "round";
  ctx.beginPath();
  for (const [a, b] of v.bones) { ctx.moveTo(F[a][0], F[a][1]); ctx.lineTo(F[b][0], F[b][1]); }
  ctx.stroke();
}
function line(p, q) { const a = project(p), b = project(q); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); }
function draw() {
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.strokeStyle = "#8a8"; ctx.lineWidth = 2; ctx.beginPath();
  if (camera === "side") { ctx.moveTo(0, canvas.height - 40); ctx.lineTo(canvas.width, canvas.height - 40); }
  else {  // the floor: a grid of half leg lengths
    ctx.lineWidth = 1;
    for (let k = -4; k <= 4; k++) {
      line([-1, 0, k / 2], [1, 0, k / 2]);
      if (Math.abs(k) <= 2) line([k / 2, 0, -2], [k / 2, 0, 2]);
    }
  }
  ctx.stroke();
  if (base) drawSkeleton(base, Math.round(frame * base.n_frames / Math.max(1, view.n_frames)), "#bbb", 5);
  if (view) drawSkeleton(view, frame, "#111", 4);
  document.getElementById("frame").value = frame;
  document.getElementById("frame-label").textContent = view ? `frame ${frame} / ${view.n_frames - 1}` : "";
}
function tick(t) {
  if (playing && view && t - last >= 1000 / view.fps) { frame = (frame + 1) % view.n_frames; last = t; draw(); }
  requestAnimationFrame(tick);
}
function addSlider(p) {
  const div = document.createElement("div"); div.className = "preset" + (p.enabled ? "" : " disabled");
  const label = document.createElement("label"), name = document.createElement("span"), val = document.createElement("span");
  name.textContent = p.name + (p.method ? ` (${p.method}${p.pose ? ", pose " + p.pose : ""})` : "");
  val.textContent = "0.00";
  label.append(name, val);
  const input = document.createElement("input");
  Object.assign(input, {type: "range", min: "-0.5", max: "1.5", step: "0.01", value: "0", disabled: !p.enabled});
  input.dataset.name = p.name;
  input.addEventListener("input", () => {
    weights[p.name] = parseFloat(input.value); val.textContent = (+input.value).toFixed(2); preview();
  });
  div.append(label, input);
  if (!p.enabled) {
    const n = document.createElement("div"); n.className = "note"; n.textContent = p.reason || "not usable"; div.append(n);
  }
  document.getElementById("presets").append(div);
}
let choices = null;
function setPaths(v) { const e = document.getElementById("paths"); e.value = v;
  document.getElementById("paths-value").textContent = (+e.value).toFixed(2); }
function setAmount(v) { const e = document.getElementById("amount"); e.value = v;
  document.getElementById("amount-value").textContent = (+e.value).toFixed(2); }
function setPosture(name, v) {
  const e = document.querySelector(`input[data-posture="${name}"]`); e.value = v; postures[name] = +e.value;
  e.parentElement.querySelector(".value").textContent = (+e.value).toFixed(2);
}
function custom() { document.getElementById("recipe").value = ""; document.getElementById("recipe-note").textContent = ""; }
function addProcedural(c) {
  choices = c;
  const paths = document.getElementById("paths");
  Object.assign(paths, {min: String(c.paths[0]), max: String(c.paths[1])});
  const amount = document.getElementById("amount");
  Object.assign(amount, {min: String(c.amount[0]), max: String(c.amount[1])});
  const timing = document.getElementById("timing");
  for (const t of c.timing) { const o = document.createElement("option"); o.value = t; o.textContent = t; timing.append(o); }
  const recipe = document.getElementById("recipe");
  for (const r of c.recipes) {
    const o = document.createElement("option");
    o.value = r.name; o.textContent = `${r.name} (${r.letters})`; recipe.append(o);
  }
  for (const p of c.postures) {
    const div = document.createElement("div"); div.className = "preset";
    const label = document.createElement("label"), name = document.createElement("span");
    const val = document.createElement("span");
    name.textContent = p.name.replace(/_/g, " "); name.title = p.what; val.className = "value"; val.textContent = "0.00";
    label.append(name, val);
    const input = document.createElement("input");
    Object.assign(input, {type: "range", min: String(c.scale[0]), max: String(c.scale[1]), step: "0.05", value: "0"});
    input.dataset.posture = p.name; postures[p.name] = 0;
    input.addEventListener("input", () => { setPosture(p.name, input.value); custom(); preview(); });
    div.append(label, input); document.getElementById("postures").append(div);
  }
  paths.addEventListener("input", () => { setPaths(paths.value); custom(); preview(); });
  amount.addEventListener("input", () => { setAmount(amount.value); custom(); preview(); });
  timing.addEventListener("change", () => { custom(); preview(); });
  recipe.addEventListener("change", () => {
    const r = c.recipes.find(x => x.name === recipe.value);
    if (!r) return;
    setPaths(r.paths); timing.value = r.timing; setAmount(r.amount);
    for (const p of c.postures) setPosture(p.name, r.postures[p.name] || 0);
    document.getElementById("recipe-note").textContent = r.describe;
    preview();
  });
}
document.getElementById("strength").addEventListener("input", e => {
  document.getElementById("strength-value").textContent = (+e.target.value).toFixed(2); preview();
});
document.getElementById("play").addEventListener("click", e => {
  playing = !playing; e.target.textContent = playing ? "Pause" : "Play";
});
document.getElementById("frame").addEventListener("input", e => { frame = parseInt(e.target.value, 10); draw(); });
document.getElementById("camera").addEventListener("change", e => { camera = e.target.value; draw(); });
canvas.addEventListener("pointerdown", e => { dragging = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
canvas.addEventListener("pointerup", () => { dragging = null; });
canvas.addEventListener("pointermove", e => {
  if (!dragging || camera !== "3d") return;
  yaw += (e.clientX - dragging[0]) * 0.5; pitch = Math.max(-10, Math.min(80, pitch + (e.clientY - dragging[1]) * 0.3));
  dragging = [e.clientX, e.clientY]; draw();
});
document.getElementById("write").addEventListener("click", () => {
  say("writing ...");
  api("/api/write", body())
    .then(r => { say(`wrote ${r.path} (${r.frames} frames)`); statusEl.dataset.writes = String(++writes); })
    .catch(e => say(e.message, true));
});
api("/api/state").then(st => {
  document.getElementById("walk").textContent = `${st.walk.name}: ${st.walk.frames} frames at ${st.walk.fps} fps`;
  document.getElementById("output").textContent = `writes ${st.output}`;
  if (!st.presets.length) say("no presets in the library (learn some with `videoloop style learn`); "
                              + "the procedural controls work without", true);
  st.presets.forEach(addSlider);
  addProcedural(st.procedural);
  preview(); requestAnimationFrame(tick);
}).catch(e => say(e.message, true));
</script>
</body>
</html>
"""
