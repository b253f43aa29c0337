// The dashboard's pages, served from memory (nothing is fetched from outside: no CDN, no
// fonts). Plain HTML + JavaScript, no framework.
#include "service/dashboard.h"

namespace p2cws::service {

const char* DashboardPageHtml() {
  return R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>P2CWS road-side unit</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{font-family:system-ui,sans-serif;margin:0;background:#111;color:#eee}
header{padding:8px 16px;background:#222;display:flex;gap:16px;align-items:center}
header a{color:#8cf} main{display:flex;flex-wrap:wrap;gap:16px;padding:16px}
#view{max-width:100%;width:768px;background:#000;border:1px solid #333}
section{min-width:420px;flex:1} table{border-collapse:collapse;width:100%;font-size:14px}
td,th{border-bottom:1px solid #333;padding:3px 6px;text-align:left}
.ok{color:#6d6}.bad{color:#f66}.advisory{color:#fd6}.warning{color:#f93}.imminent{color:#f44;font-weight:bold}
#health span{margin-right:12px}
#map{background:#1a1a1a;border:1px solid #333}
#map .road{fill:#3a3a3a;stroke:none}#map .crosswalk{fill:#ddd;fill-opacity:.35;stroke:#eee;stroke-width:1}
#map .lane{fill:none;stroke:#777;stroke-opacity:.5}#map .lane-centre{fill:none;stroke:#bbb;stroke-dasharray:6 5;stroke-width:1}
#map .footprint{fill:none;stroke:#4af;stroke-dasharray:3 3;stroke-width:1}
#map .ped{fill:#6cf;stroke:#000;stroke-width:1}#map .veh{fill:#fc6;stroke:#000;stroke-width:1}
#map .heading{stroke:#6cf;stroke-width:2}#map text{fill:#eee;font-size:11px}
#map .conflict{stroke-width:3;fill:none}#map .conflict.advisory{stroke:#fd6}#map .conflict.warning{stroke:#f93}
#map .conflict.imminent{stroke:#f44}#map .link{stroke-dasharray:4 3;stroke-width:1.5}
</style></head><body>
<header><b>P2CWS</b><span id="rsu"></span><span id="status" class="bad">connecting…</span>
<a href="/editor">site editor</a><a href="/history">history</a><a href="/report">report</a>
<a href="/metrics">metrics</a></header>
<main>
<div><img id="view" alt="annotated camera view"><div id="health"></div></div>
<section id="mapbox" hidden><h3>Bird's-eye map <small id="mapinfo"></small></h3>
<svg id="map" width="480" height="360" xmlns="http://www.w3.org/2000/svg"><g id="map-static"></g><g id="map-objects"></g></svg></section>
<section><h3>Active warnings</h3>
<table id="warnings"><thead><tr><th>conflict</th><th>level</th><th>ped</th><th>vehicle</th>
<th>TTC s</th><th>P(cross)</th><th>crosswalk</th></tr></thead><tbody></tbody></table>
<h3>Pedestrians</h3>
<table id="pedestrians"><thead><tr><th>id</th><th>P(crossing)</th><th>position m</th>
<th>crosswalk</th></tr></thead><tbody></tbody></table></section>
</main>
<script>
const f = (v, d = 2) => (v === null || v === undefined) ? '–' : Number(v).toFixed(d);
function row(cells, cls) {
  const tr = document.createElement('tr'); if (cls) tr.className = cls;
  for (const c of cells) { const td = document.createElement('td'); td.textContent = c; tr.appendChild(td); }
  return tr;
}
async function tick() {
  try {
    const s = await (await fetch('/api/state', {cache: 'no-store'})).json();
    const h = s.health || {};
    const st = document.getElementById('status');
    st.textContent = h.healthy ? 'healthy' : ('degraded: ' + (h.reasons || []).join(', '));
    st.className = h.healthy ? 'ok' : 'bad';
    document.getElementById('rsu').textContent = h.rsu_id || '';
    const hd = document.getElementById('health'); hd.innerHTML = '';
    for (const [k, v] of [['camera', h.camera_state], ['broker', h.broker_state],
        ['fps in', f(h.fps_in, 1)], ['fps processed', f(h.fps_processed, 1)],
        ['dropped', h.dropped_frames], ['latency p50 ms', f(h.latency_p50_ms, 0)],
        ['latency p99 ms', f(h.latency_p99_ms, 0)], ['frame', s.frame_index]]) {
      const e = document.createElement('span'); e.textContent = k + ': ' + v; hd.appendChild(e);
    }
    const wb = document.querySelector('#warnings tbody'); wb.innerHTML = '';
    for (const w of s.warnings) {
      wb.appendChild(row([w.conflict_id, w.level, w.pedestrian.id, w.vehicle.id,
        f(w.time_to_conflict_s, 1), f(w.p_crossing), w.crosswalk_id || '–'], w.level));
    }
    drawObjects(s);
    const pb = document.querySelector('#pedestrians tbody'); pb.innerHTML = '';
    for (const p of s.pedestrians) {
      pb.appendChild(row([p.id, f(p.p_crossing), p.position_m ? p.position_m.map(x => f(x, 1)).join(', ') : '–',
        p.crosswalk_id || '–']));
    }
  } catch (e) {
    const st = document.getElementById('status'); st.textContent = 'no connection'; st.className = 'bad';
  }
}
// The bird's-eye map (GET /api/map, site metres): x right, y (north) up; k pixels per metre so
// that the site's geometry, plus a 10 m margin, fits the SVG; objects come from /api/state.
const NS = 'http://www.w3.org/2000/svg', PAD_M = 10;
let siteMap = null, mapView = null, lastState = null;
function svgEl(tag, attrs, parent) {
  const e = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  parent.appendChild(e); return e;
}
function toMap(p) { return [(p[0] - mapView.x0) * mapView.k, (mapView.y1 - p[1]) * mapView.k]; }
function pts(list) { return list.map(p => toMap(p).map(v => v.toFixed(1)).join(',')).join(' '); }
async function loadMap() {
  try {
    const r = await fetch('/api/map', {cache: 'no-store'});
    if (!r.ok) return;  // no metres: no map
    siteMap = await r.json();
  } catch (e) { return; }
  const all = [];
  for (const c of siteMap.crosswalks) all.push(...c.polygon_m);
  for (const r of siteMap.roads) all.push(...r.polygon_m);
  for (const l of siteMap.lanes) all.push(...l.centerline_m);
  for (const c of siteMap.cameras) all.push(...c.footprint_m);
  if (!all.length) return;
  const svg = document.getElementById('map');
  const W = +svg.getAttribute('width'), H = +svg.getAttribute('height');
  const xs = all.map(p => p[0]), ys = all.map(p => p[1]);
  const x0 = Math.min(...xs) - PAD_M, x1 = Math.max(...xs) + PAD_M;
  const y0 = Math.min(...ys) - PAD_M, y1 = Math.max(...ys) + PAD_M;
  mapView = {x0, x1, y0, y1, k: Math.min(W / (x1 - x0), H / (y1 - y0))};
  const g = document.getElementById('map-static');
  for (const r of siteMap.roads) svgEl('polygon', {class: 'road', 'data-id': r.id, points: pts(r.polygon_m)}, g);
  for (const c of siteMap.cameras) svgEl('polygon', {class: 'footprint', 'data-id': c.id, points: pts(c.footprint_m)}, g);
  for (const l of siteMap.lanes) {
    svgEl('polyline', {class: 'lane', 'data-id': l.id, points: pts(l.centerline_m),
                       'stroke-width': (l.width_m * mapView.k).toFixed(1)}, g);
    svgEl('polyline', {class: 'lane-centre', points: pts(l.centerline_m)}, g);
  }
  for (const c of siteMap.crosswalks) {
    svgEl('polygon', {class: 'crosswalk', 'data-id': c.id, points: pts(c.polygon_m)}, g);
    const [u, v] = toMap(c.polygon_m[0]);
    svgEl('text', {x: u + 3, y: v - 3}, g).textContent = c.id;
  }
  document.getElementById('mapinfo').textContent = `(${siteMap.name || 'site'}, metres, north up, ` +
      `${(x1 - x0).toFixed(0)} x ${(y1 - y0).toFixed(0)} m)`;
  document.getElementById('mapbox').hidden = false;
}
function inView(p) {
  return p && p[0] >= mapView.x0 && p[0] <= mapView.x1 && p[1] >= mapView.y0 && p[1] <= mapView.y1;
}
function drawObjects(s) {
  lastState = s;
  if (!mapView) return;
  const g = document.getElementById('map-objects'); g.innerHTML = '';
  for (const w of s.warnings) {
    const pp = w.pedestrian && w.pedestrian.position_m, vp = w.vehicle && w.vehicle.position_m;
    const cp = w.conflict && w.conflict.point_m;
    if (inView(pp) && inView(vp)) {
      const [a, b] = toMap(pp), [c, d] = toMap(vp);
      svgEl('line', {class: 'conflict link ' + w.level, x1: a, y1: b, x2: c, y2: d}, g);
    }
    if (inView(cp)) {
      const [u, v] = toMap(cp);
      svgEl('path', {class: 'conflict ' + w.level, 'data-id': w.conflict_id,
                     d: `M${u - 6},${v - 6}L${u + 6},${v + 6}M${u - 6},${v + 6}L${u + 6},${v - 6}`}, g);
    }
  }
  for (const v of s.vehicles || []) {
    if (!inView(v.position_m)) continue;
    const [u, w] = toMap(v.position_m);
    const L = 4.5 * mapView.k, B = 1.8 * mapView.k;  // a car's outline, pointing along its heading
    const rot = v.heading_deg === null ? 0 : v.heading_deg;  // compass: clockwise from north = up
    svgEl('rect', {class: 'veh', 'data-id': v.id, x: -B / 2, y: -L / 2, width: B, height: L,
                   transform: `translate(${u.toFixed(1)},${w.toFixed(1)}) rotate(${rot})`}, g);
    svgEl('text', {x: u + B, y: w}, g).textContent = v.id;
  }
  for (const p of s.pedestrians) {
    if (!inView(p.position_m)) continue;
    const [u, v] = toMap(p.position_m);
    if (p.heading_deg !== null && p.heading_deg !== undefined) {
      const r = p.heading_deg * Math.PI / 180, n = 1.5 * mapView.k;  // 1.5 m arrow
      svgEl('line', {class: 'heading', x1: u, y1: v, x2: u + n * Math.sin(r), y2: v - n * Math.cos(r)}, g);
    }
    svgEl('circle', {class: 'ped', 'data-id': p.id, cx: u.toFixed(1), cy: v.toFixed(1), r: 4}, g);
    svgEl('text', {x: u + 5, y: v - 5}, g).textContent = p.id;
  }
}
function refreshImage() {
  const img = document.getElementById('view');
  const next = new Image();
  next.onload = () => { img.src = next.src; setTimeout(refreshImage, 200); };
  next.onerror = () => setTimeout(refreshImage, 1000);
  next.src = '/frame.jpg?t=' + Date.now();
}
loadMap().then(tick); setInterval(tick, 500); refreshImage();
</script></body></html>
)HTML";
}

const char* EditorPageHtml() {
  return R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>P2CWS site editor</title>
<style>
body{font-family:system-ui,sans-serif;margin:0;background:#111;color:#eee}
header{padding:8px 16px;background:#222} header a{color:#8cf}
#wrap{display:flex;gap:16px;padding:16px;flex-wrap:wrap;align-items:flex-start}
#canvas{width:768px;max-width:100%;background:#000;cursor:crosshair;border:1px solid #333}
fieldset{border:1px solid #444;margin:0 0 10px 0} input:not([type=radio]){width:90px}
#status{white-space:pre-wrap;font-family:monospace;padding:6px;background:#222;min-height:3em}
.err{color:#f66}.good{color:#6d6}
</style></head><body>
<header><b>P2CWS site editor</b> — <a href="/">dashboard</a> — <span id="path"></span></header>
<div id="wrap"><canvas id="canvas"></canvas>
<div style="min-width:300px">
<fieldset><legend>Tool</legend>
<label><input type="radio" name="tool" value="entrance" id="tool-entrance"> crosswalk entrance (2 clicks)</label><br>
<label><input type="radio" name="tool" value="polygon" id="tool-polygon" checked> polygon</label><br>
<label><input type="radio" name="tool" value="pair" id="tool-pair"> homography point pair</label><br>
<label><input type="radio" name="tool" value="move" id="tool-move"> move a point (drag)</label>
</fieldset>
<fieldset><legend>Crosswalk</legend>
<select id="crosswalk"></select> new id <input id="new-cw" value="cw1">
<button id="add-cw">add</button> <button id="del-cw">delete</button></fieldset>
<fieldset><legend>Polygon target</legend>
<select id="target"><option value="crosswalk">polygon of the selected crosswalk</option>
<option value="region">new region</option><option value="road">new road</option></select><br>
region label <input id="region-label" value="sidewalk"> ADE20K <input id="region-ade20k" value="11"><br>
road id <input id="road-id" value="road1"><br>
<button id="close-polygon">close polygon</button> <button id="undo-point">undo point</button>
<button id="del-last">delete last region/road</button></fieldset>
<fieldset><legend>Point pair (after clicking the image point)</legend>
x m <input id="pair-x" value="0"> y m <input id="pair-y" value="0"> <button id="add-pair">add pair</button>
<button id="del-pair">delete last pair</button><div id="pair-px"></div></fieldset>
<fieldset><legend>Token (saving needs it)</legend>
<input id="token" type="password" autocomplete="off" style="width:260px" placeholder="the unit's dashboard.token">
<button id="forget-token">forget</button><br><small>kept in this tab only (sessionStorage)</small></fieldset>
<button id="check">check</button> <button id="save">save</button> <button id="reload">reload</button>
<p>Reprojection error: <span id="reproj">–</span></p>
<div id="status">loading…</div>
</div></div>
<script>
const cv = document.getElementById('canvas'), ctx = cv.getContext('2d');
const bg = new Image();
let site = {}, draft = [], pairPx = null, drag = null;
const $ = id => document.getElementById(id);
const tool = () => document.querySelector('input[name=tool]:checked').value;
function status(msg, cls) { const s = $('status'); s.textContent = msg; s.className = cls || ''; }
function toPx(e) {  // the image pixel under the cursor (inside the canvas border)
  const r = cv.getBoundingClientRect();
  const u = Math.floor((e.clientX - r.left - cv.clientLeft) * cv.width / cv.clientWidth);
  const v = Math.floor((e.clientY - r.top - cv.clientTop) * cv.height / cv.clientHeight);
  return [Math.min(cv.width - 1, Math.max(0, u)), Math.min(cv.height - 1, Math.max(0, v))];
}
function cws() { return site.crosswalks || (site.crosswalks = []); }
function selectedCw() { return cws().find(c => c.id === $('crosswalk').value); }
function fillCrosswalks() {
  const sel = $('crosswalk'), cur = sel.value; sel.innerHTML = '';
  for (const c of cws()) { const o = document.createElement('option'); o.value = o.textContent = c.id; sel.appendChild(o); }
  if (cur) sel.value = cur;
}
function entrances(c) {
  const e = c.entrance_px; if (!e || !e.length) return [];
  return Array.isArray(e[0][0]) ? e : [e];
}
function poly(pts, color, close) {
  if (!pts || !pts.length) return;
  ctx.strokeStyle = color; ctx.lineWidth = 2; ctx.beginPath();
  pts.forEach((p, i) => i ? ctx.lineTo(p[0], p[1]) : ctx.moveTo(p[0], p[1]));
  if (close) ctx.closePath(); ctx.stroke();
  ctx.fillStyle = color; for (const p of pts) ctx.fillRect(p[0] - 3, p[1] - 3, 6, 6);
}
function draw() {
  ctx.clearRect(0, 0, cv.width, cv.height);
  if (bg.complete && bg.naturalWidth) ctx.drawImage(bg, 0, 0, cv.width, cv.height);
  for (const r of site.regions || []) poly(r.polygon_px, '#3c3', true);
  for (const r of site.roads || []) if (r.polygon_px) poly(r.polygon_px, '#999', true);
  for (const c of cws()) { poly(c.polygon_px, '#ff0', true); for (const e of entrances(c)) poly(e, '#f0f', false); }
  for (const p of (site.ground_plane && site.ground_plane.points) || []) {
    ctx.fillStyle = '#0cf'; ctx.fillRect(p.px[0] - 4, p.px[1] - 4, 8, 8);
    ctx.fillText(p.m[0] + ',' + p.m[1], p.px[0] + 6, p.px[1] - 6);
  }
  poly(draft, '#f80', false);
  if (pairPx) { ctx.fillStyle = '#0cf'; ctx.beginPath(); ctx.arc(pairPx[0], pairPx[1], 6, 0, 7); ctx.fill(); }
}
function allPoints() {  // every editable point, as [array, index]
  const out = [];
  const add = arr => { if (arr) arr.forEach((p, i) => out.push([arr, i])); };
  for (const r of site.regions || []) add(r.polygon_px);
  for (const r of site.roads || []) add(r.polygon_px);
  for (const c of cws()) { add(c.polygon_px); for (const e of entrances(c)) add(e); }
  for (const p of (site.ground_plane && site.ground_plane.points) || []) out.push([p, 'px']);
  return out;
}
cv.addEventListener('mousedown', e => {
  const p = toPx(e);
  if (tool() === 'move') {
    let best = null, bd = 10 * cv.width / cv.getBoundingClientRect().width;
    for (const [arr, i] of allPoints()) {
      const q = i === 'px' ? arr.px : arr[i];
      const d = Math.hypot(q[0] - p[0], q[1] - p[1]); if (d < bd) { bd = d; best = [arr, i]; }
    }
    drag = best; return;
  }
  if (tool() === 'pair') { pairPx = p; $('pair-px').textContent = 'image point ' + p.join(', '); draw(); return; }
  draft.push(p);
  if (tool() === 'entrance' && draft.length === 2) {
    const c = selectedCw(); if (!c) { status('add a crosswalk first', 'err'); draft = []; return; }
    c.entrance_px = [draft[0], draft[1]]; draft = []; status('entrance set for ' + c.id);
  }
  draw();
});
cv.addEventListener('mousemove', e => {
  if (!drag) return; const p = toPx(e);
  if (drag[1] === 'px') drag[0].px = p; else drag[0][drag[1]] = p; draw();
});
window.addEventListener('mouseup', () => { drag = null; });
$('close-polygon').onclick = () => {
  if (draft.length < 3) { status('a polygon needs at least 3 points', 'err'); return; }
  const t = $('target').value;
  if (t === 'crosswalk') { const c = selectedCw(); if (!c) { status('add a crosswalk first', 'err'); return; } c.polygon_px = draft; }
  else if (t === 'region') (site.regions = site.regions || []).push({label: $('region-label').value, ade20k: parseInt($('region-ade20k').value, 10), polygon_px: draft});
  else (site.roads = site.roads || []).push({id: $('road-id').value, polygon_px: draft});
  draft = []; status('polygon added (' + t + '); save to keep it'); draw();
};
$('undo-point').onclick = () => { draft.pop(); draw(); };
$('del-last').onclick = () => { const t = $('target').value; if (t === 'road') (site.roads || []).pop(); else (site.regions || []).pop(); draw(); };
$('add-cw').onclick = () => { const id = $('new-cw').value.trim(); if (!id || cws().some(c => c.id === id)) { status('crosswalk id empty or used', 'err'); return; }
  cws().push({id}); fillCrosswalks(); $('crosswalk').value = id; status('crosswalk ' + id + ' added: draw its entrance'); };
$('del-cw').onclick = () => { site.crosswalks = cws().filter(c => c.id !== $('crosswalk').value); fillCrosswalks(); draw(); };
$('add-pair').onclick = () => {
  if (!pairPx) { status('click the image point first', 'err'); return; }
  const m = [parseFloat($('pair-x').value), parseFloat($('pair-y').value)];
  if (!m.every(Number.isFinite)) { status('x m and y m must be numbers', 'err'); return; }
  site.ground_plane = site.ground_plane || {points: []}; site.ground_plane.points.push({px: pairPx, m});
  pairPx = null; $('pair-px').textContent = ''; draw();
};
$('del-pair').onclick = () => { if (site.ground_plane) site.ground_plane.points.pop(); draw(); };
function showReproj(r) {
  $('reproj').textContent = (r.ground_rms_error_m === null || r.ground_rms_error_m === undefined) ? 'no ground plane'
    : 'RMS ' + r.ground_rms_error_m.toFixed(3) + ' m, max ' + r.ground_max_error_m.toFixed(3) + ' m';
}
$('token').value = sessionStorage.getItem('p2cws-token') || '';
$('token').onchange = () => sessionStorage.setItem('p2cws-token', $('token').value.trim());
$('forget-token').onclick = () => { sessionStorage.removeItem('p2cws-token'); $('token').value = ''; };
async function post(dry) {
  const body = JSON.parse(JSON.stringify(site));
  for (const k of ['crosswalks', 'regions', 'roads', 'lanes']) if (!body[k] || !body[k].length) body[k] = null;
  if (body.ground_plane && !body.ground_plane.points.length) body.ground_plane = null;
  const headers = {'Content-Type': 'application/json'};
  const token = $('token').value.trim();
  if (token) { headers['Authorization'] = 'Bearer ' + token; sessionStorage.setItem('p2cws-token', token); }
  const resp = await fetch('/api/site' + (dry ? '?dry_run=1' : ''), {method: 'POST', headers,
      body: JSON.stringify({site: body})});
  const r = await resp.json();
  if (resp.status === 401) { status(r.error + '\nPaste it into the token field above.', 'err'); $('token').focus(); return; }
  if (r.ok) { status(dry ? 'valid' : 'saved', 'good'); showReproj(r); } else status(r.error, 'err');
}
$('check').onclick = () => post(true);
$('save').onclick = () => post(false);
async function load() {
  const r = await (await fetch('/api/site', {cache: 'no-store'})).json();
  if (r.error && !r.site) { status(r.error, 'err'); return; }
  site = r.site || {}; $('path').textContent = r.file || '';
  const size = site.image_size_px || [768, 576]; cv.width = size[0]; cv.height = size[1];
  fillCrosswalks(); showReproj(r);
  bg.onload = draw; bg.onerror = draw; bg.src = '/frame.jpg?raw=1&t=' + Date.now();
  status(r.error ? 'loaded; the file on disk is invalid: ' + r.error : 'loaded', r.error ? 'err' : '');
  draw();
}
$('reload').onclick = load;
load();
</script></body></html>
)HTML";
}

// The conflict history: the filters become /api/conflicts' parameters (datetime-local values,
// "2026-01-01T08:00", are the ISO form it takes, read as UTC); a click on a row shows every
// column of the record and its clip.
const char* HistoryPageHtml() {
  return R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>P2CWS conflict history</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{font-family:system-ui,sans-serif;margin:0;background:#111;color:#eee}
header{padding:8px 16px;background:#222;display:flex;gap:16px;align-items:center}
a{color:#8cf} form{padding:8px 16px;display:flex;flex-wrap:wrap;gap:12px;align-items:end}
label{display:flex;flex-direction:column;font-size:13px} input,select{background:#222;color:#eee;border:1px solid #444}
main{display:flex;flex-wrap:wrap;gap:16px;padding:0 16px 16px}
#list{flex:2;min-width:560px} #detail{flex:1;min-width:360px}
table{border-collapse:collapse;width:100%;font-size:14px}
td,th{border-bottom:1px solid #333;padding:3px 6px;text-align:left}
#conflicts tbody tr{cursor:pointer} #conflicts tbody tr:hover,#conflicts tr.sel{background:#233}
.advisory{color:#fd6}.warning{color:#f93}.imminent{color:#f44;font-weight:bold}.err{color:#f66}
video{width:100%;max-width:640px;background:#000}
</style></head><body>
<header><b>P2CWS conflict history</b><a href="/">dashboard</a><a href="/report">report</a>
<span id="status"></span></header>
<form id="filters">
<label>from (UTC)<input type="datetime-local" id="from"></label>
<label>to (UTC)<input type="datetime-local" id="to"></label>
<label>level at least<select id="min_level"><option value="">any</option>
<option>advisory</option><option>warning</option><option>imminent</option></select></label>
<label>crosswalk<input id="crosswalk" size="10" placeholder="any"></label>
<label>rows<input id="limit" type="number" min="1" max="1000" value="200" size="5"></label>
<button id="apply" type="submit">show</button></form>
<main>
<section id="list"><div id="count"></div>
<table id="conflicts"><thead><tr><th>start (UTC)</th><th>level</th><th>crosswalk</th>
<th>maneuver</th><th>min TTC s</th><th>PET s</th><th>vehicle m/s</th><th>pedestrian m/s</th>
<th>clip</th></tr></thead><tbody></tbody></table></section>
<section id="detail"><p>Click a conflict to see its record.</p></section>
</main>
<script>
const f = (v, d = 2) => (v === null || v === undefined) ? '–' : Number(v).toFixed(d);
const iso = ms => new Date(ms).toISOString().replace('T', ' ').replace('.000Z', '').replace('Z', '');
function cell(tr, text, cls) {
  const td = document.createElement('td'); td.textContent = text; if (cls) td.className = cls;
  tr.appendChild(td);
}
function show(c, tr) {
  for (const r of document.querySelectorAll('#conflicts tr.sel')) r.classList.remove('sel');
  tr.classList.add('sel');
  const d = document.getElementById('detail'); d.innerHTML = '';
  const h = document.createElement('h3');
  h.textContent = `conflict ${c.rsu_id} #${c.conflict_id}`; d.appendChild(h);
  if (c.clip_url) {
    const v = document.createElement('video');
    v.id = 'clip'; v.controls = true; v.preload = 'auto'; v.muted = true; v.src = c.clip_url;
    d.appendChild(v);
  } else {
    const p = document.createElement('p'); p.textContent = 'no clip'; d.appendChild(p);
  }
  const t = document.createElement('table'); t.id = 'record';
  for (const [k, v] of Object.entries(c)) {
    const r = document.createElement('tr');
    cell(r, k);
    cell(r, v === null ? 'NULL' : (k.endsWith('_unix_ms') ? `${v} (${iso(v)})` : String(v)));
    t.appendChild(r);
  }
  d.appendChild(t);
}
async function load(ev) {
  if (ev) ev.preventDefault();
  const q = new URLSearchParams();
  for (const k of ['from', 'to', 'min_level', 'crosswalk', 'limit']) {
    const v = document.getElementById(k).value.trim(); if (v) q.set(k, v);
  }
  const st = document.getElementById('status');
  try {
    const r = await fetch('/api/conflicts?' + q, {cache: 'no-store'});
    const j = await r.json();
    if (!r.ok) { st.textContent = j.error; st.className = 'err'; return; }
    st.textContent = ''; st.className = '';
    document.getElementById('count').textContent =
      `${j.total} conflict(s)` + (j.total > j.conflicts.length ? `, the newest ${j.conflicts.length} shown` : '');
    const tb = document.querySelector('#conflicts tbody'); tb.innerHTML = '';
    for (const c of j.conflicts) {
      const tr = document.createElement('tr');
      tr.dataset.id = `${c.rsu_id}/${c.conflict_id}`;
      cell(tr, iso(c.start_unix_ms)); cell(tr, c.max_level, c.max_level);
      cell(tr, c.crosswalk_id || '–'); cell(tr, c.maneuver); cell(tr, f(c.min_ttc_s));
      cell(tr, f(c.pet_s)); cell(tr, f(c.vehicle_speed_mps, 1)); cell(tr, f(c.pedestrian_speed_mps, 1));
      cell(tr, c.clip_url ? 'yes' : '–');
      tr.addEventListener('click', () => show(c, tr));
      tb.appendChild(tr);
    }
  } catch (e) { st.textContent = 'no connection'; st.className = 'err'; }
}
document.getElementById('filters').addEventListener('submit', load);
load();
</script></body></html>
)HTML";
}

}  // namespace p2cws::service
