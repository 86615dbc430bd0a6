// mcplan report: 3-D playback of the planned and simulated motion, and the plots, linked by
// one time. Data: the JSON in #mcplan-data (crate mcplan-report, data.rs). Forward kinematics
// is three.js's scene graph built from the URDF's joint tree.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const data = JSON.parse(document.getElementById("mcplan-data").textContent);

function decode(p) {
  let bytes;
  if (Uint8Array.fromBase64) bytes = Uint8Array.fromBase64(p.data);
  else {
    const s = atob(p.data);
    bytes = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
  }
  const kind = { f64: Float64Array, f32: Float32Array, u16: Uint16Array, u32: Uint32Array }[p.dtype];
  return new kind(bytes.buffer, 0, p.len);
}
const arrays = data.arrays.map(decode);

const COLORS = {
  planned: new THREE.Color(0x3b6fd4),
  touching: new THREE.Color(0x2e9e44),
  lost: new THREE.Color(0xd62f2f),
  waiting: new THREE.Color(0xe0b000),
  unplanned: new THREE.Color(0xf08c00),
  idle: new THREE.Color(0x9aa3b0),
};
const PALETTE = ["#3b6fd4", "#d62f2f", "#2e9e44", "#f08c00", "#7a4fc4", "#1a9fb0", "#b0418f", "#6b7a1a", "#8c564b", "#444c5c"];

// ---------- the 3-D scene ----------
THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
const viewport = document.getElementById("viewport");
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
viewport.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xeef0f3);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
const controls = new OrbitControls(camera, renderer.domElement);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(2, -3, 5);
scene.add(sun);

const ground = data.scene.ground_height;
{
  const plane = new THREE.Mesh(new THREE.PlaneGeometry(8, 8), new THREE.MeshStandardMaterial({ color: 0xdfe2e6 }));
  plane.position.z = ground - 0.0005;
  plane.name = "ground";
  scene.add(plane);
  const grid = new THREE.GridHelper(8, 40, 0xb8bec8, 0xc9ced6);
  grid.rotation.x = Math.PI / 2;
  grid.position.z = ground;
  scene.add(grid);
  for (const o of data.scene.obstacles) {
    const box = new THREE.Mesh(
      new THREE.BoxGeometry(...o.size),
      new THREE.MeshStandardMaterial({ color: 0xc8a27a, roughness: 0.9 }),
    );
    box.position.set(...o.center);
    box.rotation.z = o.yaw;
    box.name = "obstacle:" + o.name;
    scene.add(box);
  }
}

function place(object, p) {
  object.position.set(...p.position);
  object.quaternion.set(...p.quaternion_xyzw);
}

function meshGeometry(m) {
  const q = decode(m.positions);
  const positions = new Float32Array(q.length);
  for (let i = 0; i < q.length; i++) positions[i] = m.offset[i % 3] + m.step[i % 3] * q[i];
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(positions, 3));
  g.setIndex(new THREE.BufferAttribute(decode(m.indices), 1));
  return g;
}

function shapeGeometry(s) {
  switch (s.type) {
    case "mesh": return meshGeometry(s);
    case "box": return new THREE.BoxGeometry(...s.size);
    case "sphere": return new THREE.SphereGeometry(s.radius, 16, 12);
    case "cylinder": {
      const g = s.capsule ? new THREE.CapsuleGeometry(s.radius, s.length, 6, 16) : new THREE.CylinderGeometry(s.radius, s.radius, s.length, 16);
      return g.rotateX(Math.PI / 2); // three's axis is y, the URDF's z
    }
  }
  throw new Error("unknown shape " + s.type);
}
const geometries = data.robot.visuals.map((v) => shapeGeometry(v.shape));
const markerGeometry = new THREE.SphereGeometry(1, 16, 12);

// A robot instance: bodies (three.js groups in the URDF's tree), contact frames and markers.
function buildRobot(name, material) {
  const root = new THREE.Group();
  root.name = name;
  const bodies = [];
  const axes = [];
  for (const b of data.robot.bodies) {
    const body = new THREE.Group();
    body.name = "body:" + b.name;
    if (b.parent === null) {
      root.add(body);
      axes.push(null);
    } else {
      const frame = new THREE.Group();
      place(frame, b.joint.origin);
      bodies[b.parent].add(frame);
      frame.add(body);
      axes.push(new THREE.Vector3(...b.joint.axis));
    }
    bodies.push(body);
  }
  data.robot.visuals.forEach((v, k) => {
    const mesh = new THREE.Mesh(geometries[k], material);
    place(mesh, v.origin);
    bodies[v.body].add(mesh);
  });
  const contacts = {};
  for (const c of data.robot.contacts) {
    const frame = new THREE.Group();
    frame.name = "contact:" + c.name;
    place(frame, c.origin);
    const marker = new THREE.Mesh(markerGeometry, new THREE.MeshBasicMaterial({ color: COLORS.idle }));
    marker.userData.size = Math.max(c.radius, 0.012) * 1.15;
    marker.scale.setScalar(marker.userData.size);
    marker.renderOrder = 2;
    frame.add(marker);
    bodies[c.body].add(frame);
    contacts[c.name] = { frame, marker };
  }
  scene.add(root);
  return { root, bodies, axes, contacts, material };
}

function setConfiguration(robot, q) {
  let start = 0;
  if (data.robot.floating) {
    robot.bodies[0].position.set(q[0], q[1], q[2]);
    robot.bodies[0].quaternion.set(q[3], q[4], q[5], q[6]).normalize();
    start = 1;
  }
  for (let i = Math.max(start, 1); i < robot.bodies.length; i++) {
    const joint = data.robot.bodies[i].joint;
    const v = q[joint.q_index];
    if (joint.kind === "prismatic") robot.bodies[i].position.copy(robot.axes[i]).multiplyScalar(v);
    else robot.bodies[i].quaternion.setFromAxisAngle(robot.axes[i], v);
  }
}

const plannedRobot = buildRobot("planned", new THREE.MeshStandardMaterial({
  color: 0x8593a8, roughness: 0.6, metalness: 0.1, flatShading: true, side: THREE.DoubleSide,
}));

// A sampled motion: times, configurations, CoM (and the plan's support polygons).
function playback(p) {
  if (!p) return null;
  return {
    count: p.count,
    times: arrays[p.times],
    q: arrays[p.q],
    com: arrays[p.com],
    polygonOffsets: p.polygon_offsets === null ? null : arrays[p.polygon_offsets],
    polygonXY: p.polygon_xy === null ? null : arrays[p.polygon_xy],
  };
}
const plan = playback(data.plan);
const sim = data.simulation ? playback(data.simulation.playback) : null;
const simulatedRobot = sim ? buildRobot("simulated", new THREE.MeshStandardMaterial({
  color: 0xe08a3c, roughness: 0.6, metalness: 0.1, flatShading: true, side: THREE.DoubleSide,
  transparent: true, opacity: 0.45, depthWrite: false,
})) : null;
const duration = Math.max(data.duration, sim ? sim.times[sim.count - 1] : 0);

// The sample at or before t and the weight of the next one.
function locate(pb, t) {
  const times = pb.times;
  if (t <= times[0]) return [0, 0];
  if (t >= times[pb.count - 1]) return [pb.count - 1, 0];
  let lo = 0, hi = pb.count - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid; else hi = mid;
  }
  return [lo, (t - times[lo]) / (times[lo + 1] - times[lo])];
}

// The configuration at t: joints linear between samples, the base quaternion normalised.
function configurationAt(pb, t) {
  const nq = data.robot.nq;
  const [i, w] = locate(pb, t);
  const a = i * nq, b = Math.min(i + 1, pb.count - 1) * nq;
  const q = new Float64Array(nq);
  let dot = 0;
  if (data.robot.floating) for (let k = 3; k < 7; k++) dot += pb.q[a + k] * pb.q[b + k];
  for (let k = 0; k < nq; k++) {
    const sign = data.robot.floating && k >= 3 && k < 7 && dot < 0 ? -1 : 1;
    q[k] = (1 - w) * pb.q[a + k] + w * sign * pb.q[b + k];
  }
  return q;
}

function comAt(pb, t) {
  const [i, w] = locate(pb, t);
  const j = Math.min(i + 1, pb.count - 1);
  return [0, 1, 2].map((k) => (1 - w) * pb.com[3 * i + k] + w * pb.com[3 * j + k]);
}

// The plan's clock at simulation time t: it stood still during each landing wait.
function planTime(t) {
  if (!data.simulation) return t;
  let waited = 0;
  for (const w of data.simulation.waits) waited += Math.min(Math.max(t - w.start, 0), w.duration);
  return t - waited;
}

// ---------- overlays: support polygon, ellipse, CoM ----------
const overlayZ = ground + 0.003;
function lineLoop(color, points) {
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(new Float32Array(points * 3), 3));
  const line = new THREE.LineLoop(g, new THREE.LineBasicMaterial({ color, depthTest: false }));
  line.renderOrder = 3;
  line.frustumCulled = false;
  scene.add(line);
  return line;
}
const polygon = lineLoop(0x3b6fd4, 64);
polygon.name = "support-polygon";
const ellipse = lineLoop(0x1a9fb0, 64);
ellipse.name = "ellipse";
function comMarker(color, name) {
  const disc = new THREE.Mesh(new THREE.CircleGeometry(0.015, 24), new THREE.MeshBasicMaterial({ color, depthTest: false }));
  disc.renderOrder = 4;
  disc.name = name;
  scene.add(disc);
  return disc;
}
const plannedCom = comMarker(0x7a4fc4, "com:planned");
const simulatedCom = sim ? comMarker(0xd62f2f, "com:simulated") : null;

function drawPolygon(t) {
  if (!plan.polygonOffsets) return;
  const [i] = locate(plan, t + 1e-9);
  const from = plan.polygonOffsets[i], to = plan.polygonOffsets[i + 1];
  const n = Math.min(to - from, 64);
  const pos = polygon.geometry.attributes.position;
  for (let k = 0; k < n; k++) pos.setXYZ(k, plan.polygonXY[2 * (from + k)], plan.polygonXY[2 * (from + k) + 1], overlayZ);
  pos.needsUpdate = true;
  polygon.geometry.setDrawRange(0, n);
  polygon.visible = n >= 2;
}

function drawEllipse(t) {
  const e = data.ellipses.find((s) => s.start <= t && t <= s.end);
  ellipse.visible = !!e;
  if (!e) return;
  const pos = ellipse.geometry.attributes.position;
  const [c, s] = [Math.cos(e.angle), Math.sin(e.angle)];
  for (let k = 0; k < 64; k++) {
    const a = (2 * Math.PI * k) / 64;
    const x = e.semi_axes[0] * Math.cos(a), y = e.semi_axes[1] * Math.sin(a);
    pos.setXYZ(k, e.center[0] + c * x - s * y, e.center[1] + s * x + c * y, overlayZ);
  }
  pos.needsUpdate = true;
}

// ---------- contact states ----------
const within = (t, a, b) => a <= t && t <= b;
function plannedAt(phases, name, t) {
  return phases.some((p) => p.contact === name && within(t, p.start, p.end));
}
function contactState(name, t) {
  const s = data.simulation;
  const planned = plannedAt(s.planned_phases, name, t);
  const touching = s.contacts.some((c) => c.contact === name && c.intervals.some(([a, b]) => within(t, a, b)));
  if (planned && touching) return "touching";
  if (planned) return s.losses.some((l) => l.contact === name && within(t, l.start, l.end)) ? "lost" : "waiting";
  return touching ? "unplanned" : "idle";
}

// A marker in its state's colour, full size unless idle.
function mark(marker, state) {
  marker.material.color.copy(COLORS[state]);
  marker.scale.setScalar(marker.userData.size * (state === "idle" ? 0.35 : 1));
}

function colourContacts(tPlan, t) {
  for (const c of data.robot.contacts) {
    mark(plannedRobot.contacts[c.name].marker, plannedAt(data.phases, c.name, tPlan) ? "planned" : "idle");
    if (simulatedRobot) mark(simulatedRobot.contacts[c.name].marker, contactState(c.name, t));
  }
}

// ---------- time ----------
const state = { time: 0, playing: false, speed: 10, dirty: true };
const slider = document.getElementById("slider");
slider.max = String(duration);
const timeLabel = document.getElementById("time");
const keyframeSelect = document.getElementById("keyframe");
for (const k of data.keyframes) {
  const o = document.createElement("option");
  o.value = String(k.time);
  o.textContent = `state ${k.state} (${k.time.toFixed(1)} s)`;
  keyframeSelect.appendChild(o);
}
const plotViews = [];

function setTime(t) {
  state.time = Math.min(Math.max(t, 0), duration);
  const tPlan = Math.min(planTime(state.time), data.duration);
  setConfiguration(plannedRobot, configurationAt(plan, tPlan));
  const c = comAt(plan, tPlan);
  plannedCom.position.set(c[0], c[1], overlayZ + 0.001);
  if (sim) {
    setConfiguration(simulatedRobot, configurationAt(sim, state.time));
    const s = comAt(sim, state.time);
    simulatedCom.position.set(s[0], s[1], overlayZ + 0.002);
  }
  colourContacts(tPlan, state.time);
  drawPolygon(tPlan);
  drawEllipse(tPlan);
  slider.value = String(state.time);
  timeLabel.textContent = state.time.toFixed(2) + " s";
  let current = null;
  for (const k of data.keyframes) if (k.time <= tPlan + 1e-9) current = k;
  if (current) keyframeSelect.value = String(current.time);
  for (const v of plotViews) v.cursor(state.time, current ? current.state : null);
  scene.updateMatrixWorld(true);
  state.dirty = true;
}

// ---------- camera and view modes ----------
const focus = new THREE.Vector3(0, 0, ground + 0.45);
if (data.scene.obstacles.length > 0) {
  const o = data.scene.obstacles[0];
  focus.set(o.center[0] / 2, o.center[1] / 2, ground + 0.45);
}
function setCamera(view) {
  const offsets = { side: [0.1, -2.4, 0.45], front: [2.6, -0.5, 0.6], top: [0.0, -0.01, 2.8] };
  const o = offsets[view] || offsets.side;
  camera.position.set(focus.x + o[0], focus.y + o[1], focus.z + o[2]);
  controls.target.copy(focus);
  controls.update();
  state.dirty = true;
}
function setSimMode(mode) {
  if (!simulatedRobot) return;
  const m = simulatedRobot.material;
  simulatedRobot.root.visible = mode !== "hidden";
  simulatedCom.visible = mode !== "hidden";
  simulatedRobot.root.position.y = mode === "side" ? 1.2 : 0;
  m.transparent = mode !== "side";
  m.opacity = mode === "side" ? 1 : 0.45;
  m.depthWrite = mode === "side";
  m.needsUpdate = true;
  scene.updateMatrixWorld(true);
  state.dirty = true;
}

function resize() {
  const w = viewport.clientWidth, h = viewport.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  state.dirty = true;
}

// ---------- plots ----------
function niceTicks(lo, hi, n) {
  const span = hi - lo || 1;
  const step0 = Math.pow(10, Math.floor(Math.log10(span / n)));
  const step = [1, 2, 5, 10].map((m) => m * step0).find((s) => span / s <= n) || 10 * step0;
  const ticks = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-12; v += step) ticks.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return ticks;
}

class PlotView {
  constructor(plot, parent) {
    this.plot = plot;
    this.series = plot.series.map((s) => ({ name: s.name, dashed: s.dashed, x: arrays[s.x], y: arrays[s.y] }));
    const box = document.createElement("div");
    box.className = "plot";
    box.id = "plot-" + plot.id;
    const h = document.createElement("h2");
    h.textContent = plot.title;
    box.appendChild(h);
    this.area = document.createElement("div");
    this.area.className = "area";
    this.canvas = document.createElement("canvas");
    const rows = plot.kind === "gantt" ? plot.rows.length : 0;
    this.height = plot.kind === "gantt" ? 30 + 16 * rows : plot.kind === "bars" ? 190 : 170;
    this.canvas.style.height = this.height + "px";
    this.area.appendChild(this.canvas);
    this.line = document.createElement("div");
    this.line.className = "cursor";
    this.area.appendChild(this.line);
    box.appendChild(this.area);
    this.keys = document.createElement("div");
    this.keys.className = "keys";
    box.appendChild(this.keys);
    parent.appendChild(box);
    this.margin = { left: plot.kind === "gantt" ? 78 : 56, right: 10, top: 8, bottom: plot.kind === "bars" ? 62 : 24 };
    this.range();
    this.legend();
    this.canvas.addEventListener("click", (e) => this.click(e));
  }

  range() {
    const p = this.plot;
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    if (p.kind === "time" || p.kind === "gantt") [x0, x1] = [0, duration];
    for (const s of this.series) {
      for (let i = 0; i < s.x.length; i++) {
        const y = s.y[i];
        if (!Number.isFinite(y)) continue;
        if (p.kind === "key_frames") { x0 = Math.min(x0, s.x[i]); x1 = Math.max(x1, s.x[i]); }
        y0 = Math.min(y0, y); y1 = Math.max(y1, y);
      }
    }
    if (p.kind === "bars") {
      [x0, x1] = [0, p.rows.length];
      for (const g of p.bars) for (const v of g.values) if (v !== null && Number.isFinite(v)) { y0 = Math.min(y0, v); y1 = Math.max(y1, v); }
      y0 = Math.min(y0, 0);
    }
    if (p.kind === "key_frames") { x0 -= 0.5; x1 += 0.5; y0 = Math.min(y0, 0); }
    if (!Number.isFinite(y0)) [y0, y1] = [0, 1];
    if (y1 - y0 < 1e-12) { y0 -= 0.5; y1 += 0.5; }
    const pad = 0.05 * (y1 - y0);
    this.x = [x0, x1];
    this.y = p.kind === "bars" ? [y0, y1 + pad] : [y0 - pad, y1 + pad];
  }

  legend() {
    const p = this.plot;
    const items = p.kind === "gantt"
      ? [["planned", "#9dbbf0"], ["touching", "#2e9e44"], ["lost", "#d62f2f"], ["unplanned", "#f08c00"]]
      : p.kind === "bars" ? p.bars.map((g, k) => [g.name, PALETTE[k % PALETTE.length]])
        : this.series.map((s, k) => [s.name, PALETTE[k % PALETTE.length]]);
    for (const [name, color] of items) {
      const span = document.createElement("span");
      const i = document.createElement("i");
      i.style.background = color;
      span.append(i, name);
      this.keys.appendChild(span);
    }
  }

  px(x) { const m = this.margin; return m.left + ((x - this.x[0]) / (this.x[1] - this.x[0])) * (this.w - m.left - m.right); }
  py(y) { const m = this.margin; return this.height - m.bottom - ((y - this.y[0]) / (this.y[1] - this.y[0])) * (this.height - m.top - m.bottom); }

  draw() {
    const ratio = window.devicePixelRatio || 1;
    this.w = this.canvas.clientWidth || 400;
    this.canvas.width = this.w * ratio;
    this.canvas.height = this.height * ratio;
    const g = this.canvas.getContext("2d");
    g.setTransform(ratio, 0, 0, ratio, 0, 0);
    g.clearRect(0, 0, this.w, this.height);
    g.font = "11px system-ui, sans-serif";
    this.axes(g);
    const kind = this.plot.kind;
    if (kind === "gantt") this.drawGantt(g);
    else if (kind === "bars") this.drawBars(g);
    else this.drawLines(g, kind === "key_frames");
  }

  axes(g) {
    const m = this.margin, p = this.plot;
    g.strokeStyle = "#c9ced6";
    g.fillStyle = "#4a5466";
    g.lineWidth = 1;
    if (p.kind !== "bars") {
      for (const x of niceTicks(this.x[0], this.x[1], 8)) {
        const X = this.px(x);
        g.beginPath(); g.moveTo(X, m.top); g.lineTo(X, this.height - m.bottom); g.stroke();
        g.fillText(String(+x.toFixed(6)), X - 8, this.height - m.bottom + 13);
      }
    }
    if (p.kind !== "gantt") {
      for (const y of niceTicks(this.y[0], this.y[1], 5)) {
        const Y = this.py(y);
        g.beginPath(); g.moveTo(m.left, Y); g.lineTo(this.w - m.right, Y); g.stroke();
        g.fillText(String(+y.toPrecision(3)), 2, Y + 4);
      }
      if (this.y[0] < 0 && this.y[1] > 0) {
        g.strokeStyle = "#6b7483";
        g.beginPath(); g.moveTo(m.left, this.py(0)); g.lineTo(this.w - m.right, this.py(0)); g.stroke();
      }
    }
    g.fillText(p.x_label + (p.y_label ? "   [" + p.y_label + "]" : ""), m.left, this.height - 2);
  }

  drawLines(g, points) {
    this.series.forEach((s, k) => {
      g.strokeStyle = g.fillStyle = PALETTE[k % PALETTE.length];
      g.lineWidth = 1.4;
      g.setLineDash(s.dashed ? [5, 3] : []);
      g.beginPath();
      let open = false;
      for (let i = 0; i < s.x.length; i++) {
        if (!Number.isFinite(s.y[i])) { open = false; continue; }
        const X = this.px(s.x[i]), Y = this.py(s.y[i]);
        if (open) g.lineTo(X, Y); else g.moveTo(X, Y);
        open = true;
      }
      g.stroke();
      g.setLineDash([]);
      if (points) for (let i = 0; i < s.x.length; i++) {
        if (!Number.isFinite(s.y[i])) continue;
        g.beginPath(); g.arc(this.px(s.x[i]), this.py(s.y[i]), 2.6, 0, 2 * Math.PI); g.fill();
      }
    });
  }

  drawGantt(g) {
    const p = this.plot, m = this.margin;
    const band = { planned: [0, 12, "#9dbbf0"], touching: [3, 6, "#2e9e44"], lost: [1, 10, "#d62f2f"], unplanned: [3, 6, "#f08c00"] };
    p.rows.forEach((name, r) => { g.fillStyle = "#1d2430"; g.fillText(name.slice(0, 12), 2, m.top + 16 * r + 11); });
    for (const state of ["planned", "touching", "unplanned", "lost"]) {
      const [dy, h, color] = band[state];
      g.fillStyle = color;
      for (const iv of p.intervals) {
        if (iv.state !== state) continue;
        const x0 = this.px(iv.start), x1 = Math.max(this.px(iv.end), x0 + 1);
        g.fillRect(x0, m.top + 16 * iv.row + dy, x1 - x0, h);
      }
    }
  }

  drawBars(g) {
    const p = this.plot, m = this.margin;
    const n = p.rows.length, groups = p.bars.length;
    const slot = (this.w - m.left - m.right) / Math.max(n, 1);
    p.rows.forEach((name, r) => {
      p.bars.forEach((b, k) => {
        const v = b.values[r];
        if (v === null || !Number.isFinite(v)) return;
        g.fillStyle = PALETTE[k % PALETTE.length];
        const x = m.left + slot * r + (slot * 0.8 * k) / groups + slot * 0.1;
        const y0 = this.py(0), y1 = this.py(v);
        g.fillRect(x, Math.min(y0, y1), (slot * 0.8) / groups, Math.abs(y1 - y0));
      });
      g.save();
      g.fillStyle = "#1d2430";
      g.translate(m.left + slot * (r + 0.5), this.height - m.bottom + 6);
      g.rotate(Math.PI / 3);
      g.fillText(name, 0, 0);
      g.restore();
    });
  }

  cursor(t, keyState) {
    const kind = this.plot.kind;
    if (kind === "bars" || !this.w) { this.line.style.display = "none"; return; }
    const x = kind === "key_frames" ? keyState : t;
    if (x === null) { this.line.style.display = "none"; return; }
    this.line.style.display = "block";
    this.line.style.left = this.px(x) + "px";
    this.line.style.height = this.height + "px";
  }

  click(e) {
    const r = this.canvas.getBoundingClientRect();
    const m = this.margin;
    const x = this.x[0] + ((e.clientX - r.left - m.left) / (this.w - m.left - m.right)) * (this.x[1] - this.x[0]);
    if (this.plot.kind === "key_frames") {
      const k = data.keyframes.reduce((best, k) => (Math.abs(k.state - x) < Math.abs(best.state - x) ? k : best), data.keyframes[0]);
      if (k) setTime(k.time);
    } else if (this.plot.kind !== "bars") setTime(x);
  }
}

const plotsParent = document.getElementById("plots");
for (const p of data.plots) plotViews.push(new PlotView(p, plotsParent));

// ---------- page ----------
for (const line of data.summary) {
  const li = document.createElement("li");
  li.textContent = line;
  document.getElementById("summary").appendChild(li);
}
const play = document.getElementById("play");
function setPlaying(on) {
  state.playing = on;
  play.innerHTML = on ? "&#10074;&#10074;" : "&#9654;";
}
play.addEventListener("click", () => setPlaying(!state.playing));
slider.addEventListener("input", () => setTime(Number(slider.value)));
document.getElementById("speed").addEventListener("change", (e) => { state.speed = Number(e.target.value); });
keyframeSelect.addEventListener("change", () => setTime(Number(keyframeSelect.value)));
for (const b of document.querySelectorAll("[data-camera]")) b.addEventListener("click", () => setCamera(b.dataset.camera));
document.getElementById("show-plan").addEventListener("change", (e) => { plannedRobot.root.visible = e.target.checked; state.dirty = true; });
const simMode = document.getElementById("sim-mode");
if (!simulatedRobot) document.getElementById("sim-mode-label").hidden = true;
simMode.addEventListener("change", () => setSimMode(simMode.value));
document.addEventListener("keydown", (e) => { if (e.code === "Space" && e.target === document.body) { e.preventDefault(); setPlaying(!state.playing); } });
controls.addEventListener("change", () => { state.dirty = true; });
new ResizeObserver(() => { resize(); for (const v of plotViews) v.draw(); setTime(state.time); }).observe(viewport);

let last = performance.now();
function frame(now) {
  const dt = (now - last) / 1000;
  last = now;
  if (state.playing) {
    setTime(state.time + dt * state.speed);
    if (state.time >= duration) setPlaying(false);
  }
  if (state.dirty) {
    renderer.render(scene, camera);
    state.dirty = false;
    if (!window.mcplan.ready) {
      window.mcplan.ready = true;
      performance.mark("mcplan-first-frame");
    }
  }
  requestAnimationFrame(frame);
}

// What tests and scripts drive: set the time, read the scene graph and the plots' data.
window.mcplan = {
  ready: false,
  THREE, scene, camera, renderer,
  duration,
  keyframes: data.keyframes,
  setTime, setCamera, setSimMode,
  get time() { return state.time; },
  render() { renderer.render(scene, camera); },
  plot(id) {
    const v = plotViews.find((p) => p.plot.id === id);
    if (!v) return null;
    return {
      kind: v.plot.kind,
      rows: v.plot.rows,
      intervals: v.plot.intervals,
      bars: v.plot.bars,
      series: v.series.map((s) => ({ name: s.name, x: Array.from(s.x), y: Array.from(s.y) })),
    };
  },
  plotIds() { return plotViews.map((v) => v.plot.id); },
};
resize();
setCamera("side");
// A link to a time: report.html#t=SECONDS (and &view=side|front|top).
const hash = new URLSearchParams(location.hash.slice(1));
if (hash.get("view")) setCamera(hash.get("view"));
setTime(Number(hash.get("t")) || 0);
requestAnimationFrame(frame);
// The plots after the first 3-D frame: the robot is what a reader looks at first.
requestAnimationFrame(() => setTimeout(() => { for (const v of plotViews) v.draw(); setTime(state.time); }, 0));
