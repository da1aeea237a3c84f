#pragma once
/// \file
/// \brief The text of animation.html around its data (mbkin/io/animation.hpp writes the page): the
///        markup and style, and the viewer, plain JavaScript on three.js r111's global THREE and
///        THREE.OrbitControls (the non-module builds of Debian's libjs-three).
///
/// The viewer reads the JSON object in `<script id="mbkin-data">` (docs/viewer.md: the format) and
/// builds the scene once: each body a group of meshes in its own frame (bars, plate, joint spheres,
/// barrel or rod), placed per frame by its position and quaternion. The URL's hash sets the start:
/// `#t=2.5` (paused there), `#view=front|side|top|iso`, `#frames` (body frames shown), `#selftest`
/// (renders two timeline positions synchronously, reads the pixels back and writes a JSON report
/// into `<pre id="selftest">`, for headless browsers: docs/viewer.md, "Tested in a browser").

namespace mbkin::io::detail::animation {

/// \brief The page up to its scripts: the markup and style (@TITLE@ is replaced by the title).
inline const char* pageHead() {
  return R"mbkinhtml(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>@TITLE@ - mbkin animation</title>
<style>
html, body { margin: 0; height: 100%; font: 13px/1.35 system-ui, sans-serif; color: #222; background: #fafafa; }
body { display: flex; flex-direction: column; }
header { padding: 6px 10px; background: #2d3e50; color: #fff; display: flex; gap: 14px; align-items: baseline; }
header #title { font-weight: 600; font-size: 15px; }
header #info { opacity: 0.8; }
#failure-banner { padding: 6px 10px; background: #fde2e1; color: #8a1c17; border-bottom: 1px solid #e3a09c; white-space: pre-wrap; }
main { flex: 1; display: flex; min-height: 0; }
#view { flex: 1; position: relative; min-width: 0; background: #eef1f4; }
#view canvas { display: block; }
#legend { position: absolute; left: 8px; top: 8px; background: rgba(255,255,255,0.85); padding: 4px 8px; border-radius: 4px; max-height: 60%; overflow: auto; }
#legend summary { cursor: pointer; }
.sw { display: inline-block; width: 10px; height: 10px; margin-right: 4px; border-radius: 2px; vertical-align: -1px; }
#plots { width: 36%; max-width: 560px; min-width: 240px; overflow-y: auto; border-left: 1px solid #ccd; background: #fff; }
.plot { position: relative; margin: 6px 8px 10px; }
.plot h3 { margin: 0 0 2px; font-size: 12px; font-weight: 600; }
.plot canvas { display: block; }
.plot canvas.cursor { position: absolute; left: 0; bottom: 0; pointer-events: none; }
footer { display: flex; flex-wrap: wrap; gap: 8px; align-items: center; padding: 6px 10px; border-top: 1px solid #ccd; background: #f0f2f5; }
#timeline { position: relative; flex: 1; min-width: 200px; }
#scrub { width: 100%; }
#failure-marker { position: absolute; top: -3px; width: 3px; height: 22px; background: #d0302a; transform: translateX(-1px); pointer-events: none; }
#time { font-variant-numeric: tabular-nums; min-width: 12em; }
button { font: inherit; padding: 2px 8px; }
#message { padding: 20px; color: #8a1c17; }
#selftest { display: none; }
</style>
</head>
<body>
<header><span id="title"></span><span id="info"></span></header>
<div id="failure-banner" hidden></div>
<main><div id="view"><details id="legend" open><summary>bodies</summary><div id="legend-list"></div></details></div><aside id="plots"></aside></main>
<footer>
<button id="play" title="play / pause (space)">Play</button>
<div id="timeline"><input type="range" id="scrub" min="0" max="0" value="0" step="1" title="scrub (arrow keys: one frame)"></div>
<span id="time"></span>
<label>speed <select id="speed"><option>0.1</option><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option><option>4</option></select></label>
<span>view <button data-view="front" title="along +y: the x-z plane">front</button><button data-view="side" title="along -x: the y-z plane">side</button><button data-view="top" title="down -z: the x-y plane">top</button><button data-view="iso">3D</button></span>
<label><input type="checkbox" id="frames"> body frames</label>
<label><input type="checkbox" id="paths" checked> paths</label>
</footer>
<pre id="selftest"></pre>
)mbkinhtml";
}

/// \brief The viewer's script (run after three.js, OrbitControls and the data).
inline const char* pageViewer() {
  return R"mbkinjs((function () {
'use strict';
const D = JSON.parse(document.getElementById('mbkin-data').textContent);
const tParsed = performance.now();
const hash = location.hash.replace(/^#/, '');
const opts = {};
hash.split('&').forEach(function (kv) { if (kv) { const p = kv.split('='); opts[p[0]] = p.length > 1 ? decodeURIComponent(p[1]) : true; } });
const selftest = !!opts.selftest;
const NB = D.bodies.length, NF = D.t.length;
let NV = 0;
D.plots.forEach(function (p) { NV += p.series.length; });
const T0 = NF ? D.t[0] : 0;
const TL = NF ? D.t[NF - 1] : 0;
const T1 = Math.max(TL, D.failure ? D.failure.t : TL, T0 + 1e-9);
const $ = function (id) { return document.getElementById(id); };
const fmt = function (x, d) { return x === null || x === undefined ? '-' : Number(x).toPrecision(d || 4).replace(/(\.\d*?)0+(e|$)/, '$1$2').replace(/\.(e|$)/, '$1'); };

$('title').textContent = D.name || 'mbkin run';
$('info').textContent = NB + ' bodies; ' + NF + ' frames of ' + D.steps + ' steps, t = ' + fmt(T0) + ' .. ' + fmt(TL) + ' s' +
  (D.failure ? ' (failed)' : '');
if (D.failure) {
  const b = $('failure-banner');
  b.hidden = false;
  b.textContent = 'The run failed at t = ' + fmt(D.failure.t, 6) + ' s; shown: the ' + D.steps + ' step(s) solved before it.\n' + D.failure.message;
  const m = document.createElement('div');
  m.id = 'failure-marker';
  m.title = 'failed at t = ' + fmt(D.failure.t, 6) + ' s';
  $('timeline').appendChild(m);
}

// ---- poses ----
function bodyPose(f, b, pos, quat) {
  const k = (f * NB + b) * 7, P = D.pose;
  pos.set(P[k], P[k + 1], P[k + 2]);
  quat.set(P[k + 3], P[k + 4], P[k + 5], P[k + 6]);
}
const _p = new THREE.Vector3(), _q = new THREE.Quaternion();
// the global position at frame f of point s (array) of body b (-1: ground)
function world(f, b, s, out) {
  out = out || new THREE.Vector3();
  out.set(s[0], s[1], s[2]);
  if (b < 0 || !NF) return out;
  bodyPose(f, b, _p, _q);
  return out.applyQuaternion(_q).add(_p);
}
function worldDir(f, b, h, out) {
  out = out || new THREE.Vector3();
  out.set(h[0], h[1], h[2]);
  if (b < 0 || !NF) return out;
  bodyPose(f, b, _p, _q);
  return out.applyQuaternion(_q);
}

// ---- the extent of the motion: every joint point and body origin over up to 60 frames ----
const box = new THREE.Box3();
const every = Math.max(1, Math.ceil(NF / 60));
for (let f = 0; f < NF; f += every) {
  for (let b = 0; b < NB; ++b) {
    box.expandByPoint(world(f, b, [0, 0, 0]));
    D.bodies[b].points.forEach(function (s) { box.expandByPoint(world(f, b, s)); });
  }
}
D.ground.forEach(function (s) { box.expandByPoint(new THREE.Vector3(s[0], s[1], s[2])); });
if (box.isEmpty()) box.set(new THREE.Vector3(-0.5, -0.5, -0.5), new THREE.Vector3(0.5, 0.5, 0.5));
const center = box.getCenter(new THREE.Vector3());
const R = Math.max(box.getSize(new THREE.Vector3()).length(), 1e-3);
const rBar = 0.006 * R, rJoint = 0.011 * R, rBarrel = 0.014 * R, rRod = 0.008 * R;

// ---- renderer ----
const view = $('view');
let renderer;
try {
  renderer = new THREE.WebGLRenderer({ antialias: !selftest, preserveDrawingBuffer: true });
} catch (e) {
  renderer = null;
}
if (!renderer || !renderer.getContext()) {
  const m = document.createElement('div');
  m.id = 'message';
  m.textContent = 'This browser cannot draw with WebGL, so the 3D view is off; the plots are below.';
  view.appendChild(m);
}
const background = new THREE.Color(0xeef1f4);
const scene = new THREE.Scene();
scene.background = background;
const camera = new THREE.PerspectiveCamera(35, 1, R * 1e-3, R * 100);
camera.up.set(0, 0, 1);
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 0.75));
const sun = new THREE.DirectionalLight(0xffffff, 0.6);
sun.position.set(1, -2, 3);
scene.add(sun);
let controls = null;
if (renderer) {
  renderer.setPixelRatio(selftest ? 1 : (window.devicePixelRatio || 1));
  view.appendChild(renderer.domElement);
  controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.copy(center);
  controls.addEventListener('change', function () { dirty = true; });
}

// ---- the scene ----
const jointMat = new THREE.MeshPhongMaterial({ color: 0x333a44 });
const pinMat = new THREE.MeshPhongMaterial({ color: 0x8a1c17 });
const railMat = new THREE.MeshPhongMaterial({ color: 0x777777 });
const sphereGeo = new THREE.SphereGeometry(1, 14, 10);
const cylGeo = new THREE.CylinderGeometry(1, 1, 1, 14, 1);
const Y = new THREE.Vector3(0, 1, 0);
function colorOf(b) { return new THREE.Color().setHSL((b * 0.618034 + 0.07) % 1, 0.55, 0.52); }
function v3(s) { return new THREE.Vector3(s[0], s[1], s[2]); }
function bar(a, b, r, mat) {
  const d = new THREE.Vector3().subVectors(b, a), l = d.length();
  const m = new THREE.Mesh(cylGeo, mat);
  if (l < 1e-12) { m.visible = false; return m; }
  m.scale.set(r, l, r);
  m.position.addVectors(a, b).multiplyScalar(0.5);
  m.quaternion.setFromUnitVectors(Y, d.divideScalar(l));
  return m;
}
function ball(p, r, mat) {
  const m = new THREE.Mesh(sphereGeo, mat);
  m.scale.setScalar(r);
  m.position.copy(p);
  return m;
}
const groundGroup = new THREE.Group();
scene.add(groundGroup);
const groups = [];
for (let b = 0; b < NB; ++b) { const g = new THREE.Group(); groups.push(g); scene.add(g); }
function groupOf(b) { return b < 0 ? groundGroup : groups[b]; }

// a slider's travel over the run: s = h_i . (P_j - P_i), global
const cylinderOf = {};
D.sliders.forEach(function (s) {
  let lo = Infinity, hi = -Infinity, absLo = Infinity;
  for (let f = 0; f < Math.max(NF, 1); f += every) {
    const d = world(f, s.j, s.sj).sub(world(f, s.i, s.si)).dot(worldDir(f, s.i, s.hi));
    lo = Math.min(lo, d); hi = Math.max(hi, d); absLo = Math.min(absLo, Math.abs(d));
  }
  const span = Math.max(Math.abs(lo), Math.abs(hi));
  const pi = v3(s.si), hi_ = v3(s.hi).normalize();
  if (s.i >= 0 && s.j >= 0 && lo * hi > 0 && absLo > 0.05 * span) {
    // a cylinder: the barrel from s_i along the axis towards the rod, the rod back from its eye s_j
    const sign = lo > 0 ? 1 : -1, lBarrel = 0.85 * absLo, lRod = Math.min(span - 0.5 * lBarrel, absLo);
    const same = worldDir(0, s.i, s.hi).dot(worldDir(0, s.j, s.hj)) >= 0 ? 1 : -1;
    const bm = new THREE.MeshPhongMaterial({ color: colorOf(s.i) });
    const rm = new THREE.MeshPhongMaterial({ color: 0xc9ced6, shininess: 80 });
    groups[s.i].add(bar(pi, pi.clone().addScaledVector(hi_, sign * lBarrel), rBarrel, bm));
    const pj = v3(s.sj), hj = v3(s.hj).normalize();
    groups[s.j].add(bar(pj, pj.clone().addScaledVector(hj, -sign * same * lRod), rRod, rm));
    cylinderOf[s.i] = 'barrel'; cylinderOf[s.j] = 'rod';
  } else {
    // a guide: a rail on body i over the travel
    const m = 0.05 * (hi - lo) + rJoint;
    groupOf(s.i).add(bar(pi.clone().addScaledVector(hi_, lo - m), pi.clone().addScaledVector(hi_, hi + m), 0.6 * rBar, railMat));
  }
});

// each body through its points: a bar between two, an outline and a plate through more
const axes = [];
for (let b = 0; b < NB; ++b) {
  const g = groups[b], pts = D.bodies[b].points.map(v3), col = colorOf(b);
  const mat = new THREE.MeshPhongMaterial({ color: col });
  const thin = cylinderOf[b] ? 0.7 * rBar : rBar;
  pts.forEach(function (p) { g.add(ball(p, rJoint, jointMat)); });
  if (pts.length === 0) {
    const m = new THREE.Mesh(new THREE.BoxGeometry(4 * rBar, 4 * rBar, 4 * rBar), mat);
    g.add(m);
  } else if (pts.length === 1) {
    if (!cylinderOf[b]) g.add(ball(pts[0], 1.4 * rJoint, mat));
  } else if (pts.length === 2) {
    g.add(bar(pts[0], pts[1], thin, mat));
  } else {
    const c = new THREE.Vector3();
    pts.forEach(function (p) { c.add(p); });
    c.divideScalar(pts.length);
    // the plane's normal: the largest cross product of two points about the centroid
    const n = new THREE.Vector3(), t = new THREE.Vector3();
    let far = pts[0];
    pts.forEach(function (p) { if (p.distanceTo(c) > far.distanceTo(c)) far = p; });
    for (let a = 0; a < pts.length; ++a)
      for (let e = a + 1; e < pts.length; ++e) {
        t.subVectors(pts[a], c).cross(new THREE.Vector3().subVectors(pts[e], c));
        if (t.length() > n.length()) n.copy(t);
      }
    const u = new THREE.Vector3().subVectors(far, c).normalize();
    if (n.length() < 1e-6 * Math.pow(far.distanceTo(c), 2)) {
      // in a line: bars in order along it
      pts.sort(function (p, q) { return p.dot(u) - q.dot(u); });
      for (let k = 0; k + 1 < pts.length; ++k) g.add(bar(pts[k], pts[k + 1], thin, mat));
    } else {
      n.normalize();
      const w = new THREE.Vector3().crossVectors(n, u);
      const ang = function (p) { const d = new THREE.Vector3().subVectors(p, c); return Math.atan2(d.dot(w), d.dot(u)); };
      pts.sort(function (p, q) { return ang(p) - ang(q); });
      const pos = [];
      for (let k = 0; k < pts.length; ++k) {
        const p = pts[k], q = pts[(k + 1) % pts.length];
        g.add(bar(p, q, thin, mat));
        pos.push(c.x, c.y, c.z, p.x, p.y, p.z, q.x, q.y, q.z);
      }
      const geo = new THREE.BufferGeometry();
      geo.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
      geo.computeVertexNormals();
      g.add(new THREE.Mesh(geo, new THREE.MeshPhongMaterial({ color: col, transparent: true, opacity: 0.35, side: THREE.DoubleSide, depthWrite: false })));
    }
  }
  const ax = new THREE.AxesHelper(0.08 * R);
  ax.visible = !!opts.frames;
  g.add(ax);
  axes.push(ax);
}
// ground: pins, and a grid in the plane z = the lowest point
D.ground.forEach(function (s) {
  const m = new THREE.Mesh(new THREE.BoxGeometry(2.2 * rJoint, 2.2 * rJoint, 2.2 * rJoint), pinMat);
  m.position.copy(v3(s));
  groundGroup.add(m);
});
const grid = new THREE.GridHelper(2 * R, 20, 0xb8c0cc, 0xd5dae1);
grid.rotation.x = Math.PI / 2;
grid.position.set(center.x, center.y, box.min.z - 0.02 * R);
scene.add(grid);
const groundAxes = new THREE.AxesHelper(0.12 * R);
groundAxes.visible = !!opts.frames;
scene.add(groundAxes);
axes.push(groundAxes);

// links (distance constraints and drivers): lines between their points
const links = D.links.map(function (l) {
  const geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.Float32BufferAttribute([0, 0, 0, 0, 0, 0], 3));
  const line = new THREE.Line(geo, new THREE.LineBasicMaterial({ color: 0xd9822b }));
  scene.add(line);
  return { l: l, line: line };
});
// traces: the whole path of each point output, and a marker on it
const traceColors = [0x1f77b4, 0xd62728, 0x2ca02c, 0x9467bd, 0xff7f0e, 0x17becf];
const traces = D.traces.map(function (tr, k) {
  const pos = [];
  for (let f = 0; f < NF; ++f) { const p = world(f, tr.body, tr.s); pos.push(p.x, p.y, p.z); }
  const geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  const color = traceColors[k % traceColors.length];
  const path = new THREE.Line(geo, new THREE.LineBasicMaterial({ color: color }));
  const mark = ball(new THREE.Vector3(), 1.3 * rJoint, new THREE.MeshPhongMaterial({ color: color }));
  scene.add(path); scene.add(mark);
  return { tr: tr, path: path, mark: mark };
});

// legend
(function () {
  const list = $('legend-list');
  const add = function (color, text) {
    const d = document.createElement('div');
    const s = document.createElement('span');
    s.className = 'sw'; s.style.background = color;
    d.appendChild(s); d.appendChild(document.createTextNode(text));
    list.appendChild(d);
  };
  for (let b = 0; b < NB; ++b) add('#' + colorOf(b).getHexString(), D.bodies[b].name + (cylinderOf[b] ? ' (' + cylinderOf[b] + ')' : ''));
  if (D.ground.length) add('#8a1c17', 'ground pins');
  D.traces.forEach(function (tr, k) { add('#' + new THREE.Color(traceColors[k % traceColors.length]).getHexString(), 'path: ' + tr.name); });
  if (NB > 8 && !selftest) $('legend').open = false;
})();

// ---- plots ----
const plots = [];
(function () {
  const panel = $('plots');
  if (!D.plots.length) panel.style.display = 'none';
  const colors = ['#d62728', '#2ca02c', '#1f77b4'];
  let offset = 0;
  D.plots.forEach(function (p) {
    const div = document.createElement('div');
    div.className = 'plot';
    const h = document.createElement('h3');
    h.textContent = p.name + ' (' + p.unit + ')' + (p.series.length > 1 ? ': ' + p.series.join(', ') : '');
    const base = document.createElement('canvas'), cur = document.createElement('canvas');
    cur.className = 'cursor';
    div.appendChild(h); div.appendChild(base); div.appendChild(cur);
    panel.appendChild(div);
    plots.push({ p: p, base: base, cur: cur, offset: offset, colors: p.series.length > 1 ? colors : ['#1f4e96'] });
    offset += p.series.length;
  });
})();
// Each series in a band of its own (a point's x, y and z, say, whose ranges may differ by orders
// of magnitude), with its own range; the time axis is shared and marks the failure.
const PAD_L = 56, PAD_R = 8, PAD_T = 4, PAD_B = 16, BAND = 84, BAND_MULTI = 54;
function drawPlots() {
  plots.forEach(function (pl) {
    const n = pl.p.series.length, bh = n > 1 ? BAND_MULTI : BAND;
    const w = Math.max(200, pl.base.parentNode.clientWidth), h = PAD_T + n * bh + PAD_B;
    [pl.base, pl.cur].forEach(function (c) { c.width = w; c.height = h; });
    pl.w = w; pl.h = h; pl.bh = bh; pl.lo = []; pl.hi = [];
    const g = pl.base.getContext('2d');
    g.fillStyle = '#fff'; g.fillRect(0, 0, w, h);
    g.font = '10px sans-serif';
    for (let s = 0; s < n; ++s) {
      let lo = Infinity, hi = -Infinity;
      for (let f = 0; f < NF; ++f) {
        const v = D.values[f * NV + pl.offset + s];
        if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      }
      if (!(hi >= lo)) { lo = -1; hi = 1; }
      if (hi - lo <= 1e-9 * Math.max(1, Math.abs(hi))) { const e = 0.005 * Math.max(1e-6, Math.abs(hi)); lo -= e; hi += e; }
      const m = 0.08 * (hi - lo);
      pl.lo.push(lo - m); pl.hi.push(hi + m);
      const top = PAD_T + s * bh;
      g.strokeStyle = '#ccd'; g.lineWidth = 1; g.strokeRect(PAD_L + 0.5, top + 0.5, w - PAD_L - PAD_R, bh - 1);
      g.fillStyle = '#555'; g.textAlign = 'right';
      g.fillText(fmt(hi), PAD_L - 4, top + 10);
      g.fillText(fmt(lo), PAD_L - 4, top + bh - 3);
      const color = pl.colors[s % pl.colors.length];
      if (n > 1) { g.fillStyle = color; g.textAlign = 'left'; g.fillText(pl.p.series[s], PAD_L + 4, top + 11); }
      g.strokeStyle = color; g.lineWidth = 1.5;
      g.beginPath();
      let pen = false;
      for (let f = 0; f < NF; ++f) {
        const v = D.values[f * NV + pl.offset + s];
        if (v === null) { pen = false; continue; }
        const x = px(pl, D.t[f]), y = py(pl, s, v);
        if (pen) g.lineTo(x, y); else g.moveTo(x, y);
        pen = true;
      }
      g.stroke();
    }
    g.fillStyle = '#555';
    g.textAlign = 'left'; g.fillText(fmt(T0) + ' s', PAD_L, h - 3);
    g.textAlign = 'right'; g.fillText(fmt(T1) + ' s', w - PAD_R, h - 3);
    if (D.failure) {
      const x = px(pl, D.failure.t);
      g.strokeStyle = '#d0302a'; g.setLineDash([4, 3]); g.lineWidth = 1.5;
      g.beginPath(); g.moveTo(x, PAD_T); g.lineTo(x, h - PAD_B); g.stroke(); g.setLineDash([]);
      g.fillStyle = '#d0302a'; g.textAlign = 'right'; g.fillText('failed', x - 3, h - 3);
    }
  });
}
function px(pl, t) { return PAD_L + (pl.w - PAD_L - PAD_R) * (t - T0) / (T1 - T0); }
function py(pl, s, v) { return PAD_T + s * pl.bh + 2 + (pl.bh - 4) * (pl.hi[s] - v) / (pl.hi[s] - pl.lo[s]); }
function drawCursors(f) {
  plots.forEach(function (pl) {
    const g = pl.cur.getContext('2d');
    g.clearRect(0, 0, pl.w, pl.h);
    if (!NF) return;
    const x = px(pl, D.t[f]);
    g.strokeStyle = '#222'; g.lineWidth = 1;
    g.beginPath(); g.moveTo(x + 0.5, PAD_T); g.lineTo(x + 0.5, pl.h - PAD_B); g.stroke();
    g.font = '10px sans-serif';
    for (let s = 0; s < pl.p.series.length; ++s) {
      const v = D.values[f * NV + pl.offset + s];
      if (v === null) continue;
      const color = pl.colors[s % pl.colors.length];
      g.fillStyle = color;
      g.beginPath(); g.arc(x, py(pl, s, v), 3, 0, 2 * Math.PI); g.fill();
      // the value at the cursor, at the band's right
      g.textAlign = 'right';
      g.fillText(fmt(v, 5), pl.w - PAD_R - 3, PAD_T + s * pl.bh + 11);
    }
  });
}

// ---- the timeline ----
const scrub = $('scrub');
scrub.max = String(Math.max(0, NF - 1));
if (D.failure) $('failure-marker').style.left = (100 * (D.failure.t - T0) / (T1 - T0)) + '%';
let frame = 0, simTime = T0, playing = false, dirty = true, speed = 1;
function setFrame(f) {
  frame = Math.max(0, Math.min(NF - 1, f | 0));
  if (!NF) return;
  for (let b = 0; b < NB; ++b) bodyPose(frame, b, groups[b].position, groups[b].quaternion);
  links.forEach(function (k) {
    const a = world(frame, k.l.i, k.l.si), c = world(frame, k.l.j, k.l.sj);
    const attr = k.line.geometry.attributes.position;
    attr.setXYZ(0, a.x, a.y, a.z); attr.setXYZ(1, c.x, c.y, c.z); attr.needsUpdate = true;
  });
  traces.forEach(function (k) { world(frame, k.tr.body, k.tr.s, k.mark.position); });
  scrub.value = String(frame);
  $('time').textContent = 't = ' + D.t[frame].toFixed(3) + ' s  (' + (frame + 1) + ' / ' + NF + ')';
  drawCursors(frame);
  dirty = true;
}
function frameAt(t) {
  let lo = 0, hi = NF - 1;
  while (lo < hi) { const m = (lo + hi + 1) >> 1; if (D.t[m] <= t) lo = m; else hi = m - 1; }
  return lo;
}
function play(on) {
  playing = on && NF > 1;
  $('play').textContent = playing ? 'Pause' : 'Play';
  if (playing && frame >= NF - 1) { simTime = T0; setFrame(0); }
}
$('play').onclick = function () { play(!playing); };
scrub.oninput = function () { play(false); setFrame(+scrub.value); simTime = D.t[frame]; };
$('speed').onchange = function () { speed = +this.value; };
$('frames').checked = !!opts.frames;
$('frames').onchange = function () { const on = this.checked; axes.forEach(function (a) { a.visible = on; }); dirty = true; };
$('paths').onchange = function () { const on = this.checked; traces.forEach(function (k) { k.path.visible = on; }); dirty = true; };
document.addEventListener('keydown', function (e) {
  if (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT') return;  // the slider has its own keys
  if (e.key === ' ') { play(!playing); e.preventDefault(); }
  else if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') { play(false); setFrame(frame + (e.key === 'ArrowRight' ? 1 : -1)); simTime = D.t[frame]; e.preventDefault(); }
});

// ---- views ----
function setView(name) {
  const dirs = { front: [0, -1, 0], side: [1, 0, 0], top: [0, 0, 1], iso: [0.9, -1.6, 0.8] };
  const d = new THREE.Vector3().fromArray(dirs[name] || dirs.iso).normalize();
  const dist = 0.6 * R / Math.tan(camera.fov * Math.PI / 360) * Math.max(1, 1 / Math.max(camera.aspect, 0.3));
  camera.up.set(0, name === 'top' ? 1 : 0, name === 'top' ? 0 : 1);
  camera.position.copy(center).addScaledVector(d, dist);
  camera.lookAt(center);
  if (controls) { controls.target.copy(center); controls.update(); }
  dirty = true;
}
document.querySelectorAll('button[data-view]').forEach(function (b) { b.onclick = function () { setView(b.getAttribute('data-view')); }; });

function resize() {
  const w = Math.max(100, view.clientWidth), h = Math.max(100, view.clientHeight);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  if (renderer) renderer.setSize(w, h);
  drawPlots();
  drawCursors(frame);
  dirty = true;
}
window.addEventListener('resize', function () { resize(); });
resize();
setView(opts.view || 'iso');
let firstFrameMs = null;
function render() {
  if (renderer) renderer.render(scene, camera);
  if (firstFrameMs === null) firstFrameMs = performance.now();
  dirty = false;
}

// one step of playback: the simulated time advances by the wall time elapsed times the speed
// (at most 0.25 s at once, after a stall), looping at the end
function advance(seconds) {
  if (!playing) return;
  simTime += Math.min(0.25, seconds) * speed;
  if (simTime > TL) simTime = T0 + (simTime - TL) % Math.max(TL - T0, 1e-9);
  const f = frameAt(simTime);
  if (f !== frame) setFrame(f);
}
if (selftest) {
  runSelftest();
} else {
  if (opts.t !== undefined) { setFrame(frameAt(+opts.t)); simTime = D.t[frame] || T0; } else { setFrame(0); play(NF > 1); }
  let last = performance.now();
  const tick = function (now) {
    advance((now - last) / 1000);
    last = now;
    if (dirty) render();
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}

// The self-test (#selftest): two timeline positions rendered and read back, the failure marker
// looked up, the render rate measured, all synchronously (before the load event, so that
// `chromium --headless --dump-dom` prints the report), written as JSON into <pre id="selftest">.
function runSelftest() {
  const report = { frames: NF, bodies: NB, steps: D.steps, plots: D.plots.length, traces: D.traces.length,
    failed: !!D.failure, failureMarker: !!document.getElementById('failure-marker'),
    failureTime: D.failure ? D.failure.t : null, failureBanner: D.failure ? $('failure-banner').textContent : null,
    webgl: !!renderer, loadMs: Math.round(tParsed), bytes: document.documentElement.outerHTML.length };
  if (renderer && NF) {
    const gl = renderer.getContext();
    const W = gl.drawingBufferWidth, H = gl.drawingBufferHeight;
    report.canvas = [W, H];
    const read = function () { const a = new Uint8Array(W * H * 4); gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, a); return a; };
    const bg = [Math.round(background.r * 255), Math.round(background.g * 255), Math.round(background.b * 255)];
    setFrame(0); render();
    report.firstFrameMs = Math.round(firstFrameMs);
    const a = read();
    const f2 = Math.round(0.6 * (NF - 1));
    setFrame(f2); render();
    const b = read();
    let nonBlank = 0, changed = 0;
    for (let k = 0; k < a.length; k += 4) {
      if (Math.abs(a[k] - bg[0]) + Math.abs(a[k + 1] - bg[1]) + Math.abs(a[k + 2] - bg[2]) > 24) ++nonBlank;
      if (Math.abs(a[k] - b[k]) + Math.abs(a[k + 1] - b[k + 1]) + Math.abs(a[k + 2] - b[k + 2]) > 24) ++changed;
    }
    report.positions = [D.t[0], D.t[f2]];
    report.nonBlankPixels = nonBlank;
    report.changedPixels = changed;
    // the standard views: each draws the mechanism (pixels other than the background)
    report.views = {};
    ['front', 'side', 'top', 'iso'].forEach(function (v) {
      setView(v); render();
      const p = read();
      let n = 0;
      for (let k = 0; k < p.length; k += 4)
        if (Math.abs(p[k] - bg[0]) + Math.abs(p[k + 1] - bg[1]) + Math.abs(p[k + 2] - bg[2]) > 24) ++n;
      report.views[v] = n;
    });
    // playback: from the start at speed 2, 0.2 s of wall time (ten steps of 20 ms) take the
    // simulated time 0.4 s on (looped over the run's span), and the frame shown is the one there
    setFrame(0); simTime = T0; speed = 2; play(true);
    for (let k = 0; k < 10; ++k) advance(0.02);
    const span = TL - T0, expected = span > 0 ? T0 + 0.4 % span : T0;
    report.played = { to: simTime, expected: expected, frame: frame };
    report.playOk = NF < 2 || (Math.abs(simTime - expected) < 1e-6 && frame === frameAt(simTime) && (expected < D.t[1] || frame > 0));
    play(false); speed = 1;
    // render rate: frames drawn and finished (a one-pixel read waits for each) in one second
    const one = new Uint8Array(4);
    const start = performance.now();
    let n = 0;
    while (performance.now() - start < 1000) {
      setFrame(n % NF); render(); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, one); ++n;
    }
    report.renderFps = Math.round(n / ((performance.now() - start) / 1000));
  }
  report.viewsDrawn = !!report.views && Object.keys(report.views).every(function (v) { return report.views[v] > 500; });
  report.ok = report.webgl && NF > 0 && report.nonBlankPixels > 500 && (NF < 2 || report.changedPixels > 50) &&
    report.viewsDrawn && report.playOk && (!report.failed || report.failureMarker);
  const pre = $('selftest');
  pre.textContent = JSON.stringify(report);
  pre.setAttribute('data-ok', report.ok ? 'true' : 'false');
}
})();
)mbkinjs";
}

}  // namespace mbkin::io::detail::animation
