// contactd-view's page: the robot from its URDF (three.js + urdf-loader), the
// contacts and segment wrenches drawn on it, the residuals over time (uPlot),
// the health state; fed by /api/log (a recorded log, with a time slider) or
// /api/live (server-sent events from the LCM subscriber).
//
// Frames are in the base frame of contactd's messages (the URDF's root link),
// z up: the scene uses that frame as its world. Every number the page shows
// comes from the server (contactd_tools: the segment wrenches with their
// moments about the sensor origins, the colours); the page only draws.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { CSS2DRenderer, CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';
import URDFLoader from 'urdf-loader';
import uPlot from 'uplot';

const $ = (id) => document.getElementById(id);
const BACKGROUND = 0xf2f2f2;
const FORCE_SCALE = 0.01;        // m per N of a contact or segment force arrow
const MOMENT_SCALE = 0.1;        // m per N·m of a segment moment arrow
const WRENCH_MIN_N = 1.0;        // segment forces below this are noise: not drawn
const PLOT_WINDOW_S = 20;        // live: seconds of residuals kept in the plots
const STALE_S = 1.0;             // live: no message for this long: the badge says so (status comes at 10 Hz)
// The flags a user must see: the point is missing or uncertain, or the link is in doubt.
let WARN_FLAGS = [];             // from the server (contactd_tools.messages.WARN_FLAGS)

// What tests and scripts can read: window.contactdView.
const api = { ready: false, mode: null, t: 0, meshes: { offered: 0, loaded: 0, failed: 0 },
              drawn: { contacts: [], wrenches: [] } };
window.contactdView = api;

// Icons drawn as SVG: no glyph of a system font is needed.
const ICON = {
  play: '<svg viewBox="0 0 16 16" width="14" height="14" aria-hidden="true"><path d="M4 2.5v11l9-5.5z" fill="currentColor"/></svg>',
  pause: '<svg viewBox="0 0 16 16" width="14" height="14" aria-hidden="true"><path d="M3.5 2.5h3v11h-3zM9.5 2.5h3v11h-3z" fill="currentColor"/></svg>',
};
function setIcon(el, name, text = '') {
  el.innerHTML = ICON[name] + (text ? `<span>${text}</span>` : '');
  el.dataset.icon = name;
}

function fail(msg) {
  api.failed = msg;
  $('error').hidden = false;
  $('error').textContent = 'contactd-view: ' + msg;
  console.error('contactd-view: ' + msg);
}

async function getJSON(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return r.json();
}

// ---------------------------------------------------------------- scene

const wrap = $('scene');
const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setClearColor(BACKGROUND);
wrap.appendChild(renderer.domElement);
const labels = new CSS2DRenderer();
labels.domElement.style.position = 'absolute';
labels.domElement.style.inset = '0';
labels.domElement.style.pointerEvents = 'none';
wrap.appendChild(labels.domElement);

const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 50);
camera.up.set(0, 0, 1);
camera.position.set(1.55, -1.35, 1.05);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0.25, 0, 0.4);
controls.update();
scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(2, -3, 4);
scene.add(sun);
const grid = new THREE.GridHelper(2, 20, 0xbbbbbb, 0xdddddd);
grid.rotation.x = Math.PI / 2;    // the helper lies in x-z; the floor is x-y
scene.add(grid);
scene.add(new THREE.AxesHelper(0.15));
const overlay = new THREE.Group();   // contacts and wrenches, redrawn at every frame
scene.add(overlay);

let needsRender = true;
controls.addEventListener('change', () => { needsRender = true; });
function resize() {
  const w = wrap.clientWidth, h = wrap.clientHeight;
  renderer.setSize(w, h);
  labels.setSize(w, h);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  needsRender = true;
}
new ResizeObserver(resize).observe(wrap);
let rendered = 0;
function loop() {
  if (needsRender) {
    needsRender = false;
    renderer.render(scene, camera);
    placeLabels();
    labels.render(scene, camera);
    rendered++;
  }
  requestAnimationFrame(loop);
}

// Unlit, drawn over everything: a contact must never hide behind a link.
function markerMaterial(color, opts = {}) {
  return new THREE.MeshBasicMaterial({ color, depthTest: false, depthWrite: false, ...opts });
}

function arrow(from, dir, length, color, radius, onTop = true) {
  const g = new THREE.Group();
  const head = Math.min(0.05, 0.35 * length), shaft = Math.max(length - head, 1e-4);
  const mat = onTop ? markerMaterial(color) : new THREE.MeshPhongMaterial({ color });
  const s = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, shaft, 12), mat);
  s.position.y = shaft / 2;
  const c = new THREE.Mesh(new THREE.ConeGeometry(radius * 2.6, head, 16), mat);
  c.position.y = shaft + head / 2;
  g.add(s, c);
  g.position.copy(from);
  g.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dir.clone().normalize());
  g.traverse(o => { o.renderOrder = 10; });
  return g;
}

// A label at the tail of a contact's arrow, laid out away from the contact
// point on the screen (placeLabels, before every draw): it never covers its
// own marker.
function label(text, color, at, awayFrom) {
  const el = document.createElement('div');
  el.className = 'label3d';
  el.style.color = color;
  el.textContent = text;
  const o = new CSS2DObject(el);
  o.position.copy(at);
  o.userData.awayFrom = awayFrom ? awayFrom.clone() : null;
  return o;
}

const _a = new THREE.Vector3(), _b = new THREE.Vector3();
function placeLabels() {
  for (const o of overlay.children) {
    if (!o.isCSS2DObject || !o.userData.awayFrom) continue;
    _a.copy(o.position).project(camera);
    _b.copy(o.userData.awayFrom).project(camera);
    // a label that would leave the scene is shifted back into it
    const W = wrap.clientWidth, x = (_a.x + 1) / 2 * W, w = Math.max(o.element.offsetWidth || 1, 1);
    let cx = _a.x >= _b.x ? -0.05 : 1.05;
    cx = Math.min(Math.max(cx, (x + w - W + 4) / w), (x - 4) / w);
    o.center.set(cx, _a.y >= _b.y ? 1.1 : -0.1);
  }
}

// ---------------------------------------------------------------- robot

let robot = null;
let meta = null;
const segColor = {};

async function loadRobot() {
  const text = await (await fetch('/robot.urdf')).text();
  const loader = new URDFLoader();
  loader.parseCollision = true;
  loader.parseVisual = true;
  // The server's URDF names only meshes it serves (/mesh/...): none is missing.
  loader.loadMeshCb = (path, manager, material, done) => {
    api.meshes.offered++;
    loader.defaultMeshLoader(path, manager, material, (obj, err) => {
      if (err) { api.meshes.failed++; fail(`mesh ${path}: ${err.message || err}`); }
      else { api.meshes.loaded++; }
      done(obj, err);
      needsRender = true;
    });
  };
  robot = loader.parse(text);
  api.meshes.visualLinks = meta.rig.visual_links.length;
  const hasVisual = new Set(meta.rig.visual_links);
  for (const [name, link] of Object.entries(robot.links)) {
    const mat = new THREE.MeshLambertMaterial({ color: linkTint(name) });
    const vmat = new THREE.MeshPhongMaterial({ color: linkTint(name), shininess: 20 });
    for (const child of link.children) {
      child.userData.link = name;
      child.userData.linkHasVisual = hasVisual.has(name);
      if (child.isURDFCollider) child.traverse(o => { if (o.isMesh) o.material = mat; });
      // Meshes load later: their material is set when they arrive (below).
      if (child.isURDFVisual) child.traverse(o => { if (o.isMesh) o.material = vmat; });
      child.userData.material = child.isURDFVisual ? vmat : mat;
    }
  }
  // A visual mesh that arrives takes its link's tint (the segment's colour
  // family, as in every picture the tools make).
  loader.manager.onLoad = () => {
    robot.traverse(o => {
      if (o.isURDFVisual) { const m = o.userData.material; o.traverse(x => { if (x.isMesh && m) x.material = m; }); }
    });
    needsRender = true;
  };
  scene.add(robot);
  api.robotLinks = Object.keys(robot.links).length;
  applyShapeToggles();
}

// Links wear a pale tint of their segment's colour (the server's, the same
// in every picture the tools make); the contacts on them the full colour,
// so a marker always stands out from the link it is on.
function linkTint(name) {
  return new THREE.Color(meta.rig.link_tints[name] || meta.rig.no_segment_color);
}
api.linkTint = (name) => '#' + linkTint(name).getHexString();

function applyShapeToggles() {
  if (!robot) return;
  const col = $('show-collision').checked, vis = $('show-visual').checked;
  robot.traverse(o => {
    // With visuals on, a link that has none shows its collision shapes.
    if (o.isURDFCollider) o.visible = col || (vis && !o.userData.linkHasVisual);
    if (o.isURDFVisual) o.visible = vis;
  });
  needsRender = true;
}
for (const id of ['show-collision', 'show-visual', 'show-wrench']) {
  $(id).addEventListener('change', () => { applyShapeToggles(); redraw(); });
}

function setPose(frame) {
  if (!robot || !frame) return;
  const names = api.jointNames;
  for (let i = 0; i < names.length; i++) {
    const j = robot.joints[names[i]];
    if (j && frame.q[i] !== null) j.setJointValue(frame.q[i]);
  }
  robot.updateMatrixWorld(true);
}

// ---------------------------------------------------------------- overlay

const v3 = (a) => new THREE.Vector3(a[0], a[1], a[2]);
const norm = (a) => Math.hypot(a[0], a[1], a[2]);

function placed(mesh, p) {
  mesh.position.copy(p);
  mesh.renderOrder = 11;
  return mesh;
}

function drawContacts(msg) {
  api.drawn.contacts = [];
  if (!msg) return;
  for (const k of msg.contacts) {
    const color = segColor[k.segment] || meta.rig.no_segment_color;
    const fl = new Set(k.flag_names);
    const f = v3(k.force_base), fn = f.length();
    const drawn = { segment: k.segment, link: k.link, localized: fl.has('localized'), flags: k.flag_names,
                    point: fl.has('localized') ? k.point_base : null };
    let tagAt = null;
    if (fl.has('localized')) {
      const p = v3(k.point_base);
      overlay.add(placed(new THREE.Mesh(new THREE.SphereGeometry(0.018, 20, 16), markerMaterial(color)), p));
      if (fl.has('grazing')) {    // the point is ill-conditioned along the line: a cage around it
        overlay.add(placed(new THREE.Mesh(new THREE.SphereGeometry(0.032, 12, 8),
                                          markerMaterial(color, { wireframe: true })), p));
      }
      if (fn > 0) {     // drawn from outside, pointing at the point: the push
        const len = Math.min(Math.max(fn * FORCE_SCALE, 0.05), 0.4);
        const from = p.clone().addScaledVector(f, -len / fn);
        overlay.add(arrow(from, f, len, color, 0.005));
        tagAt = from;
      } else tagAt = p;
    } else if (fn > 0) {
      // No point: the force's central axis, x = f × m / |f|², dashed.
      const m = v3(k.moment_base);
      const x = f.clone().cross(m).divideScalar(fn * fn);
      const d = f.clone().divideScalar(fn);
      const geo = new THREE.BufferGeometry().setFromPoints([x.clone().addScaledVector(d, -0.4),
                                                            x.clone().addScaledVector(d, 0.4)]);
      const line = new THREE.Line(geo, new THREE.LineDashedMaterial({ color, dashSize: 0.03, gapSize: 0.02,
                                                                      depthTest: false }));
      line.computeLineDistances();
      line.renderOrder = 10;
      overlay.add(line);
      drawn.axis = [x.x, x.y, x.z];
      tagAt = x;    // the axis's point nearest the base origin
    }
    if (tagAt) {
      const warn = k.flag_names.filter(n => WARN_FLAGS.includes(n)).map(n => n.replace(/_/g, ' '));
      overlay.add(label(`${k.segment}${k.link ? ' · ' + k.link : ''} · ${fn.toFixed(1)} N` +
                        (warn.length ? ' · ' + warn.join(', ') : ''), color, tagAt,
                        drawn.point ? v3(drawn.point) : null));
    }
    api.drawn.contacts.push(drawn);
  }
}

// Segment wrenches at their sensors: force and moment about the sensor
// origin (the server's), drawn over the robot like the contacts (a
// wrench inside a link would be hidden by it).
function drawWrenches(frame) {
  api.drawn.wrenches = [];
  if (!frame || !$('show-wrench').checked) return;
  for (const s of meta.rig.segments) {
    const w = frame.segment_wrench[s.name];
    if (!w || w.force.some(x => x === null) || w.moment.some(x => x === null)) continue;
    const at = v3(w.at), f = v3(w.force), fn = f.length(), m = v3(w.moment), mn = m.length();
    if (fn < WRENCH_MIN_N) continue;
    const color = new THREE.Color(segColor[s.name]).multiplyScalar(0.6);
    overlay.add(arrow(at, f, Math.min(fn * FORCE_SCALE, 0.5), color, 0.007));
    if (mn * MOMENT_SCALE > 0.02) overlay.add(arrow(at, m, Math.min(mn * MOMENT_SCALE, 0.4), color, 0.003));
    api.drawn.wrenches.push({ segment: s.name, at: w.at, force: w.force, moment: w.moment });
  }
}

// ---------------------------------------------------------------- panels

function stateName(code) { return meta.states[code] || String(code); }

// live: null, or why the data is not current ('stale': nothing for a
// while, grey; 'lost': no connection to the server, red).
let liveProblem = null;
function showHealth(st, frame) {
  const el = $('state');
  const name = st ? st.state_name : (frame ? stateName(frame.state) : '…');
  if (liveProblem) {
    el.textContent = liveProblem.kind === 'lost' ? 'NO CONNECTION' : 'NO DATA';
    el.className = 'state ' + (liveProblem.kind === 'lost' ? 'LOST' : 'STALE');
    el.title = `last state ${name}`;
    $('cause').textContent = liveProblem.text;
    api.badge = el.className;
    return;
  }
  el.textContent = name;
  el.className = 'state ' + name;
  el.title = '';
  api.badge = el.className;
  $('cause').textContent = st ? st.cause : '';
  if (!st) { $('health').textContent = 'no status message yet'; return; }
  const stale = st.sensor_names.filter((_, i) => st.sensor_stale[i]);
  const buses = st.bus_names.map((b, i) => `${b} ${st.bus_state[i]}`).join(', ');
  const bad = (v) => v ? `<span class="bad">${v}</span>` : '0';
  $('health').innerHTML =
    `state <b>${st.state_name}</b> since tick ${st.transition_tick} (${st.transitions} transitions)<br>` +
    `loop ${st.rate_hz} Hz, ${st.realtime ? 'SCHED_FIFO' : '<span class="bad">not real-time</span>'}, ` +
    `overruns ${bad(st.overruns)}, ring drops ${bad(st.ring_drops)}, wake p99 ${(st.wake_p99_ns / 1000).toFixed(1)} µs<br>` +
    `stale sensors: ${stale.length ? '<span class="bad">' + stale.join(', ') + '</span>' : 'none'}, ` +
    `stale joints: ${bad(st.joints_stale)}<br>buses: ${buses}`;
}

function showTables(con, frame) {
  const tb = $('contacts').querySelector('tbody');
  const rows = [];
  for (const k of (con ? con.contacts : [])) {
    const fl = k.flag_names.filter(n => n !== 'new' && n !== 'joint_checked' && n !== 'localized')
      .map(n => `<span class="${WARN_FLAGS.includes(n) ? 'warn' : ''}">${n.replace(/_/g, ' ')}</span>`).join('');
    const p = k.flag_names.includes('localized') ? k.point_base.map(x => (x * 1000).toFixed(0)).join(', ') : '—';
    rows.push(`<tr data-segment="${k.segment}"><td><span class="sw" style="background:${segColor[k.segment]}"></span> ${k.segment}</td>` +
              `<td>${k.link || '—'}</td><td class="fn">${norm(k.force_base).toFixed(2)}</td><td>${p}</td><td class="flags">${fl}</td></tr>`);
  }
  if (con && con.nsuppressed) {
    rows.push(`<tr><td colspan="5" class="bad">suppressed (stale sensor): ${con.suppressed.join(', ')}</td></tr>`);
  }
  tb.innerHTML = rows.join('') || '<tr><td colspan="5">no contact</td></tr>';
  const sb = $('sensors').querySelector('tbody');
  const srows = [];
  if (frame) {
    for (const s of meta.rig.segments) {
      const w = frame.segment_wrench[s.name];
      const i = api.sensorNames.indexOf(s.name);
      const valid = i >= 0 && frame.sensor_valid[i];
      const ok = w && !w.force.some(x => x === null);
      srows.push(`<tr data-segment="${s.name}"><td><span class="sw" style="background:${segColor[s.name]}"></span> ${s.name}</td>` +
                 `<td class="fn">${ok ? norm(w.force).toFixed(2) : '—'}</td><td class="mn">${ok ? norm(w.moment).toFixed(3) : '—'}</td>` +
                 `<td>${valid ? 'valid, age ' + frame.sensor_age_us[i] + ' µs' : '<span class="bad">not valid</span>'}</td></tr>`);
    }
  }
  sb.innerHTML = srows.join('');
}

// ---------------------------------------------------------------- plots

// Two kinds of plot: the joint residuals (N·m), and per segment the force
// |f| (N, left axis) and the moment about its sensor |m| (N·m, right axis)
// with the detection levels (force_on, moment_on, dashed) of the newest
// status message: what detection compares (docs/tuning.md).
const plots = [];
const PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f',
                 '#bcbd22', '#17becf'];
let levels = {};       // segment -> {force_on, moment_on}

function makePlots(jointNames) {
  const host = $('plots');
  host.innerHTML = '';
  plots.length = 0;
  const width = host.clientWidth || 520;
  const cursorLine = (u) => {
    if (api.mode !== 'log') return;
    const x = u.valToPos(api.t, 'x', true);
    const c = u.ctx;
    c.save(); c.strokeStyle = '#000'; c.lineWidth = 1;
    c.beginPath(); c.moveTo(x, u.bbox.top); c.lineTo(x, u.bbox.top + u.bbox.height); c.stroke(); c.restore();
  };
  const timeAxis = { label: 't (s)', size: 36, values: (u, ticks) => ticks.map(v => v.toFixed(1)) };
  const mk = (title, series, axes, scales) => {
    const div = document.createElement('div');
    div.className = 'plot';
    div.innerHTML = `<div class="plot-title">${title}</div>`;
    host.appendChild(div);
    const u = new uPlot({
      width, height: 140, legend: { live: false }, scales: { x: { time: false }, ...scales },
      series: [{ label: 't (s)' }, ...series], axes: [timeAxis, ...axes],
      hooks: { draw: [cursorLine] },
    }, [[], ...series.map(() => [])], div);
    plots.push(u);
    return u;
  };
  mk('joint residuals', jointNames.map((n, i) => ({ label: n.replace(/^panda_/, ''), stroke: PALETTE[i % PALETTE.length],
                                                      width: 1, points: { show: false } })),
     [{ label: 'N·m', size: 54, space: 18, values: (u, t) => t.map(v => +v.toFixed(2)) }], {});
  for (const s of meta.rig.segments) {
    const c = segColor[s.name];
    mk(`${s.name}: segment wrench at its sensor, and the detection levels`, [
      { label: '|f| N', stroke: c, width: 1.5, scale: 'N', points: { show: false } },
      { label: 'force_on', stroke: c, width: 1, dash: [6, 4], scale: 'N', points: { show: false } },
      { label: '|m| N·m', stroke: '#444', width: 1, scale: 'Nm', points: { show: false } },
      { label: 'moment_on', stroke: '#444', width: 1, dash: [6, 4], scale: 'Nm', points: { show: false } },
    ], [{ label: 'N', scale: 'N', size: 54, space: 18, values: (u, t) => t.map(v => +v.toFixed(1)) },
        { label: 'N·m', scale: 'Nm', side: 1, size: 54, space: 18, grid: { show: false }, values: (u, t) => t.map(v => +v.toFixed(2)) }],
    { N: { range: (u, lo, hi) => [0, Math.max(hi, 1) * 1.05] }, Nm: { range: (u, lo, hi) => [0, Math.max(hi, 0.1) * 1.05] } });
  }
}

// levels(t): the detection levels in force at t, from the status messages
function levelAt(statusList, t, seg, key) {
  const st = at(statusList, t);
  if (!st || !st.segment_names) return null;
  const i = st.segment_names.indexOf(seg);
  return i >= 0 ? st[key][i] : null;
}

// frames: a list of row frames; statusList: the status messages (sorted by t)
function setPlots(frames, statusList) {
  const t = frames.map(f => f.t);
  const nj = api.jointNames.length;
  const cols = [[t]];
  for (let j = 0; j < nj; j++) cols[0].push(frames.map(f => f.joint_residual[j]));
  for (const s of meta.rig.segments) {
    const fN = frames.map(f => { const w = f.segment_wrench[s.name]; return w && w.force[0] !== null ? norm(w.force) : null; });
    const mN = frames.map(f => { const w = f.segment_wrench[s.name]; return w && w.moment[0] !== null ? norm(w.moment) : null; });
    const fo = frames.map(f => levelAt(statusList, f.t, s.name, 'force_on'));
    const mo = frames.map(f => levelAt(statusList, f.t, s.name, 'moment_on'));
    cols.push([t, fN, fo, mN, mo]);
  }
  plots.forEach((u, i) => u.setData(cols[i]));
  api.plotted = { frames: frames.length, tEnd: t.length ? t[t.length - 1] : null };
  api.axisLabels = plots.flatMap(u => u.axes.map(a => a.label).filter(Boolean));
}

// ---------------------------------------------------------------- one instant

let current = { frame: null, contacts: null, status: null };
function redraw() {
  overlay.traverse(o => { if (o.geometry) o.geometry.dispose(); });
  overlay.clear();
  setPose(current.frame);
  drawContacts(current.contacts);
  drawWrenches(current.frame);
  showTables(current.contacts, current.frame);
  showHealth(current.status, current.frame);
  api.frame = current.frame;
  api.contacts = current.contacts;
  api.status = current.status;
  needsRender = true;
}

// Last element with .t <= t (arrays sorted by t); null before the first.
function atIndex(ts, t) {
  let lo = 0, hi = ts.length - 1, best = -1;
  while (lo <= hi) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] <= t) { best = mid; lo = mid + 1; } else hi = mid - 1;
  }
  return best;
}
function at(arr, t) {
  let lo = 0, hi = arr.length - 1, best = -1;
  while (lo <= hi) {
    const mid = (lo + hi) >> 1;
    if (arr[mid].t <= t) { best = mid; lo = mid + 1; } else hi = mid - 1;
  }
  return best < 0 ? null : arr[best];
}

// The log's columns (logdoc.py) as row frames, the shape live frames have.
function rowsOf(F) {
  const rows = [];
  for (let i = 0; i < F.t.length; i++) {
    const segment_wrench = {};
    for (const [name, w] of Object.entries(F.segment_wrench)) {
      segment_wrench[name] = { force: w.force[i], moment: w.moment[i], at: w.at[i] };
    }
    rows.push({ t: F.t[i], utime: F.utime[i], tick: F.tick[i], state: F.state[i], q: F.q[i],
                joint_residual: F.joint_residual[i], joint_valid: F.joint_valid[i], sensor_force: F.sensor_force[i],
                sensor_valid: F.sensor_valid[i], sensor_age_us: F.sensor_age_us[i], segment_wrench });
  }
  return rows;
}

// ---------------------------------------------------------------- events on the time line

const EVENT_LABEL = { contact_onset: 'onset', contact_release: 'release', contact_suspended: 'suspended',
                      transition: 'state' };
function eventText(e) {
  if (e.kind_name === 'transition') return `${stateName(e.from_state)} → ${stateName(e.to_state)}${e.cause ? ': ' + e.cause : ''}`;
  const f = e.force_base ? norm(e.force_base).toFixed(1) + ' N' : '';
  return `${EVENT_LABEL[e.kind_name] || e.kind_name} ${e.segment}${e.link ? ' · ' + e.link : ''} ${f}`;
}
function eventColor(e) {
  return e.kind_name === 'transition' ? '#444' : (segColor[e.segment] || meta.rig.no_segment_color);
}
// Marks on the time slider (log) and the newest events in a list (both modes).
function showEventMarks(events, tEnd, seek) {
  const host = $('marks');
  host.innerHTML = '';
  for (const e of events) {
    const m = document.createElement('button');
    m.className = 'mark ' + e.kind_name;
    m.style.left = `${100 * Math.min(Math.max(e.t / Math.max(tEnd, 1e-9), 0), 1)}%`;
    m.style.background = eventColor(e);
    m.title = `${e.t.toFixed(3)} s: ${eventText(e)}`;
    m.addEventListener('click', () => seek(e.t));
    host.appendChild(m);
  }
  api.eventMarks = events.length;
}
function showEventList(events, upTo) {
  const shown = events.filter(e => upTo === null || e.t <= upTo).slice(-8).reverse();
  $('events').innerHTML = shown.map(e => `<div><span class="sw" style="background:${eventColor(e)}"></span>` +
    `<span class="et">${e.t.toFixed(3)} s</span> ${eventText(e)}</div>`).join('') || '<div>no event yet</div>';
}

// ---------------------------------------------------------------- log mode

function startLog(log) {
  const slider = $('slider'), play = $('play'), speed = $('speed');
  const frames = rowsOf(log.frames);
  const tEnd = Math.max(log.duration, ...log.contacts.map(c => c.t), 0);
  $('player').hidden = false;
  slider.max = tEnd;
  $('source').textContent = `log ${meta.log.name} (${meta.log.duration.toFixed(2)} s, ` +
    `${meta.log.counts.residual} residuals, ${meta.log.counts.contacts} contacts messages, ${meta.log.counts.events} events)`;
  setPlots(frames, log.status);
  const ts = frames.map(f => f.t);
  const seek = (t) => {
    api.t = Math.min(Math.max(t, 0), tEnd);
    slider.value = api.t;
    $('tlabel').textContent = api.t.toFixed(3) + ' s';
    const i = atIndex(ts, api.t);
    current = { frame: frames[Math.max(i, 0)], contacts: at(log.contacts, api.t), status: at(log.status, api.t) };
    $('clock').textContent = current.frame ? `tick ${current.frame.tick}` : '';
    redraw();
    showEventList(log.events, api.t);
    plots.forEach(u => u.redraw(false));
  };
  showEventMarks(log.events, tEnd, seek);
  let playing = false, last = 0;
  const step = (now) => {
    if (!playing) return;
    const dt = (now - last) / 1000; last = now;
    let t = api.t + dt * parseFloat(speed.value);
    if (t >= tEnd) { t = tEnd; playing = false; setIcon(play, 'play'); }
    seek(t);
    if (playing) requestAnimationFrame(step);
  };
  const toggle = () => {
    playing = !playing;
    setIcon(play, playing ? 'pause' : 'play');
    if (playing) { if (api.t >= tEnd) seek(0); last = performance.now(); requestAnimationFrame(step); }
  };
  setIcon(play, 'play');
  play.addEventListener('click', toggle);
  slider.addEventListener('input', () => seek(parseFloat(slider.value)));
  window.addEventListener('keydown', (e) => { if (e.code === 'Space' && e.target.tagName !== 'SELECT') { e.preventDefault(); toggle(); } });
  api.seek = seek;
  api.events = log.events;
  const q = new URLSearchParams(location.search);
  seek(q.has('t') ? parseFloat(q.get('t')) : 0);
  if (q.get('play') === '1') toggle();
}

// ---------------------------------------------------------------- live mode

function startLive() {
  $('source').textContent = `live on ${meta.live.url}`;
  // The footer holds a pause button: a paused view keeps what it shows
  // (to look at a contact) while the subscriber goes on receiving.
  $('player').hidden = false;
  for (const id of ['slider', 'tlabel', 'speed', 'marks']) $(id).hidden = true;
  const pause = $('play');
  const buf = [], statusList = [], events = [];
  let paused = false, newest = null;
  // Resuming shows what arrived meanwhile at once (the stream may have ended).
  const show = (latest) => {
    current = latest;
    api.t = current.frame ? current.frame.t : 0;
    $('clock').textContent = current.frame ? `tick ${current.frame.tick}` : '';
    redraw();
    showEventList(events, null);
  };
  const setPaused = (p) => {
    paused = p;
    setIcon(pause, p ? 'play' : 'pause', p ? 'resume' : 'pause');
    if (!p && newest) show(newest);
  };
  setPaused(false);
  pause.addEventListener('click', () => setPaused(!paused));
  api.pause = setPaused;
  let plotDirty = false, lastMsg = performance.now();
  const es = new EventSource('/api/live');
  es.onmessage = (ev) => {
    const b = JSON.parse(ev.data);
    lastMsg = performance.now();
    if (liveProblem) { liveProblem = null; }
    const latest = { ...(newest || current) };
    if (b.frames.length) {
      // A daemon that restarted (or a log played again) starts its time over.
      if (buf.length && b.frames[0].t < buf[buf.length - 1].t) { buf.length = 0; statusList.length = 0; events.length = 0; }
      buf.push(...b.frames);
      latest.frame = b.frames[b.frames.length - 1];
      const tmin = latest.frame.t - PLOT_WINDOW_S;
      while (buf.length && buf[0].t < tmin) buf.shift();
      plotDirty = true;
    }
    if (b.contacts.length) latest.contacts = b.contacts[b.contacts.length - 1];
    if (b.status) { latest.status = b.status; statusList.push(b.status); if (statusList.length > 4000) statusList.shift(); plotDirty = true; }
    if (b.events && b.events.length) { events.push(...b.events); if (events.length > 200) events.splice(0, events.length - 200); }
    api.batches = (api.batches || 0) + 1;
    api.liveEvents = events.length;
    newest = latest;
    if (paused) return;
    show(latest);
  };
  es.onerror = () => {
    liveProblem = { kind: 'lost', text: 'no connection to contactd-view' };
    if (!paused) showHealth(current.status, current.frame);
  };
  // Plots follow the stream at 5 Hz, whatever the rhythm of the batches:
  // the last batch of a stream that ends is drawn too.
  setInterval(() => {
    if (plotDirty && !paused && buf.length) { plotDirty = false; setPlots(buf, statusList); plots.forEach(u => u.redraw(false)); }
  }, 200);
  // The daemon publishes status at 10 Hz: silence for STALE_S is worth saying.
  setInterval(() => {
    const quiet = (performance.now() - lastMsg) / 1000;
    if (quiet > STALE_S && es.readyState === 1 && (!liveProblem || liveProblem.kind !== 'lost')) {
      liveProblem = { kind: 'stale', text: `nothing received for ${quiet.toFixed(0)} s` };
      if (!paused) showHealth(current.status, current.frame);
    } else if (es.readyState === 1 && liveProblem && liveProblem.kind === 'lost') {
      liveProblem = quiet > STALE_S ? { kind: 'stale', text: `nothing received for ${quiet.toFixed(0)} s` } : null;
    }
  }, 250);
}

// ---------------------------------------------------------------- start

async function main() {
  meta = await getJSON('/api/meta');
  api.mode = meta.mode;
  WARN_FLAGS = meta.warn_flags;
  for (const s of meta.rig.segments) segColor[s.name] = s.color;
  api.tints = Object.fromEntries(meta.rig.segments.map(s => [s.name, api.linkTint(s.links[0] || s.link)]));
  $('legend').innerHTML = meta.rig.segments.map(s =>
    `<div><span class="sw" style="background:${s.color}"></span>${s.name} (${s.links.length} links)</div>`).join('');
  // Visuals by default where the description has them, collision shapes as
  // an option (?collision=1 / ?visual=0 in the address set them too).
  const q0 = new URLSearchParams(location.search);
  const hasVisual = meta.rig.visual_links.length > 0;
  $('show-visual').parentElement.hidden = !hasVisual;
  $('show-visual').checked = hasVisual && q0.get('visual') !== '0';
  $('show-collision').checked = !hasVisual || q0.get('collision') === '1';
  resize();
  await loadRobot();
  api.jointNames = meta.joint_names;
  api.sensorNames = meta.sensor_names;
  makePlots(api.jointNames);
  if (meta.mode === 'log') startLog(await getJSON('/api/log'));
  else startLive();
  requestAnimationFrame(loop);
  // ready once the scene has been drawn twice with the first data (meshes, if
  // any, arrive asynchronously: api.meshes tells how many did).
  const waitRendered = (n) => new Promise(res => {
    const start = rendered;
    const check = () => (rendered - start >= n ? res() : requestAnimationFrame(check));
    needsRender = true; check();
  });
  await waitRendered(1);
  api.ready = true;
}

// For tests: the camera's view-projection (column-major, as three.js keeps it)
// and the canvas's place in the page, so a point of the base frame can be
// found in a screenshot.
api.viewProjection = () => {
  camera.updateMatrixWorld();
  return new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse).elements.slice();
};
api.canvasRect = () => { const r = renderer.domElement.getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; };
api.redrawAt = (t) => api.seek && api.seek(t);

main().catch(e => { console.error(e.stack || e); fail(e.message || String(e)); });
