// toro_view page: replays one run folder. The world is z-up as in the recordings (camera.up = +z), so
// every recorded vector goes into three.js unchanged.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import URDFLoader from 'urdf-loader';
import uPlot from 'uplot';
import { parseCsv, buildReplay, indexAtTime, decimate, CONTACTS } from './data.js';

const $ = (id) => document.getElementById(id);
const FORCE_SCALE = 0.001; // [m/N] arrow length per newton
const FORCE_MIN = 5; // [N] smaller forces get no arrow
const CONTACT_FRAME = { r_sole: 'r_sole', l_sole: 'l_sole', r_hand: 'r_hand_contact', l_hand: 'l_hand_contact' };
const FOOT_LINK = { r_sole: 'r_foot', l_sole: 'l_foot' };
const COLORS = { com: 0xff8c1a, dcm: 0x2f7dff, vrp: 0x1fae4b, true_com: 0x8a8a8a, force: 0xd94a8c, support: 0xf3d36b };
const PHASE_COLORS = { idle: '#9aa3ae', hold: '#6c7a89', push: '#e08a1e', rise: '#2f7dff', standing: '#1fae4b', abort: '#d0312d' };

function setStatus(text, error = false) {
  const s = $('status');
  s.textContent = text;
  s.classList.toggle('error', error);
}

async function fetchText(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status} ${(await r.text()).trim()}`);
  return r.text();
}

/**
 * The contact sphere of each hand frame as the simulator picks it: the sphere collider of the frame's
 * parent link nearest the frame (sim_bridge places the wall and the armrests at these spheres).
 */
function handSpheres(urdfText) {
  const doc = new DOMParser().parseFromString(urdfText, 'application/xml');
  const xyz = (el) => {
    const o = el && el.querySelector(':scope > origin');
    const v = o && o.getAttribute('xyz') ? o.getAttribute('xyz').trim().split(/\s+/).map(Number) : [0, 0, 0];
    return new THREE.Vector3(...v);
  };
  const out = {};
  for (const frame of ['r_hand_contact', 'l_hand_contact']) {
    const joint = [...doc.querySelectorAll('robot > joint')].find(
      (j) => j.querySelector('child') && j.querySelector('child').getAttribute('link') === frame,
    );
    if (!joint) continue;
    const parent = joint.querySelector('parent').getAttribute('link');
    const at = xyz(joint);
    const link = [...doc.querySelectorAll('robot > link')].find((l) => l.getAttribute('name') === parent);
    let best = null;
    for (const c of link ? link.querySelectorAll(':scope > collision') : []) {
      const s = c.querySelector('geometry > sphere');
      if (!s) continue;
      const d = xyz(c).distanceTo(at);
      if (!best || d < best.d) best = { d, radius: Number(s.getAttribute('radius')) };
    }
    if (best) out[frame] = best.radius;
  }
  return out;
}

/** Convex hull (counter-clockwise, monotone chain) of 2D points [[x, y], ...]. */
function convexHull(points) {
  const p = points.slice().sort((a, b) => a[0] - b[0] || a[1] - b[1]);
  if (p.length < 3) return p;
  const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  const lower = [];
  for (const q of p) {
    while (lower.length >= 2 && cross(lower[lower.length - 2], lower[lower.length - 1], q) <= 0) lower.pop();
    lower.push(q);
  }
  const upper = [];
  for (let i = p.length - 1; i >= 0; --i) {
    while (upper.length >= 2 && cross(upper[upper.length - 2], upper[upper.length - 1], p[i]) <= 0) upper.pop();
    upper.push(p[i]);
  }
  return lower.slice(0, -1).concat(upper.slice(0, -1));
}

function box(size, center, color, opacity = 1) {
  const m = new THREE.Mesh(
    new THREE.BoxGeometry(size[0], size[1], size[2]),
    new THREE.MeshStandardMaterial({ color, roughness: 0.9, transparent: opacity < 1, opacity, depthWrite: opacity === 1 }),
  );
  m.position.set(center[0], center[1], center[2]);
  return m;
}

function vec3Of(v, fallback) {
  return Array.isArray(v) && v.length === 3 && v.every(Number.isFinite) ? v : fallback;
}

class Viewer {
  constructor(info, replay, robot, urdfText) {
    this.info = info;
    this.replay = replay;
    this.robot = robot;
    this.index = 0;
    this.playing = false;
    this.speed = 1;
    this.dirty = true;
    this.base = replay.baseSources[0] || null;
    this.jointNames = Object.entries(robot.joints)
      .filter(([, j]) => j.jointType !== 'fixed')
      .map(([name]) => name);
    const missing = replay.jointNames.filter((j) => !robot.joints[j]);
    if (missing.length) throw new Error(`bridge.csv joints not in the URDF: ${missing.join(', ')}`);
    this.handRadius = handSpheres(urdfText);

    const container = $('view3d');
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xdfe5ec);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(-2, -3, 5);
    this.scene.add(sun);

    this.styleRobot();
    this.scene.add(robot);
    this.dynamic = new THREE.Group(); // everything that moves besides the robot: arrows, markers, polygon
    this.scene.add(this.dynamic);
    this.buildOverlays();

    this.applyPose(0);
    this.placement = this.buildScene();

    // A fixed camera computed from the first pose only, so a given run always gives the same picture.
    const c0 = this.firstCom();
    this.camera = new THREE.PerspectiveCamera(35, 1, 0.05, 50);
    this.camera.up.set(0, 0, 1);
    const target = new THREE.Vector3(c0.x + 0.1, 0, 0.72);
    this.camera.position.copy(target).add(new THREE.Vector3(-1.0, -3.1, 1.45));
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.copy(target);
    this.controls.update();
    this.controls.addEventListener('change', () => (this.dirty = true));
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  styleRobot() {
    const trunk = new THREE.MeshStandardMaterial({ color: 0xa9b6c6, roughness: 0.6, metalness: 0.1 });
    const right = new THREE.MeshStandardMaterial({ color: 0xd39a7f, roughness: 0.6, metalness: 0.1 });
    const left = new THREE.MeshStandardMaterial({ color: 0x8fb0d6, roughness: 0.6, metalness: 0.1 });
    for (const [name, link] of Object.entries(this.robot.links)) {
      const mat = name.startsWith('r_') ? right : name.startsWith('l_') ? left : trunk;
      for (const child of link.children) {
        if (!child.isURDFVisual) continue;
        child.traverse((o) => {
          if (o.isMesh) o.material = mat;
        });
      }
    }
  }

  firstCom() {
    const m = this.replay.markers;
    const src = m.true_com || m.com;
    if (src && Number.isFinite(src[0][0])) return { x: src[0][0] };
    return { x: this.robot.position.x };
  }

  /** Ground, wall and chair as the simulator placed them (sim_bridge's rules; its logged values first). */
  buildScene() {
    const sc = this.info.scene || {};
    const logged = this.info.logged_placement || {};
    const notes = [];
    const placement = { wall_x: null, wall_x_fk: null, seat_top: null, armrest_top: null, from_log: [] };
    const sphere = {};
    for (const [frame, r] of Object.entries(this.handRadius)) {
      const p = new THREE.Vector3();
      this.robot.links[frame].getWorldPosition(p);
      sphere[frame] = { p, r };
    }
    const ground = sc.ground || {};
    if (ground.enabled !== false) {
      const plane = new THREE.Mesh(
        new THREE.PlaneGeometry(8, 8),
        new THREE.MeshStandardMaterial({ color: 0xc8cdd3, roughness: 1 }),
      );
      this.scene.add(plane);
      const grid = new THREE.GridHelper(8, 16, 0x8892a0, 0xa5adb8);
      grid.rotation.x = Math.PI / 2;
      grid.position.z = 0.0005;
      this.scene.add(grid);
      const axes = new THREE.AxesHelper(0.25);
      axes.position.z = 0.001;
      this.scene.add(axes);
    } else notes.push('no ground');
    if (sc.wall && sc.wall.enabled !== false) {
      const size = vec3Of(sc.wall.size, [0.2, 3.0, 2.5]);
      const spheres = Object.values(sphere);
      if (spheres.length) placement.wall_x_fk = Math.max(...spheres.map((s) => s.p.x + s.r));
      if (typeof sc.wall.distance === 'number') placement.wall_x = sc.wall.distance;
      else if (logged.wall_x !== null && logged.wall_x !== undefined) {
        placement.wall_x = logged.wall_x;
        placement.from_log.push('wall');
      } else placement.wall_x = placement.wall_x_fk;
      if (placement.wall_x !== null) {
        this.scene.add(box(size, [placement.wall_x + size[0] / 2, 0, size[2] / 2], 0xb9a98f, 0.45));
        notes.push(`wall face at x = ${placement.wall_x.toFixed(3)} m`);
      }
    }
    if (sc.chair && sc.chair.enabled !== false) {
      const seat = sc.chair.seat || {};
      const arm = sc.chair.armrests || {};
      const seatSize = vec3Of(seat.size, [0.45, 0.5, 0.05]);
      const cxy = Array.isArray(seat.center_xy) ? seat.center_xy : [-0.4, 0];
      if (typeof seat.height === 'number') placement.seat_top = seat.height;
      else if (logged.seat_top !== null && logged.seat_top !== undefined) {
        placement.seat_top = logged.seat_top;
        placement.from_log.push('seat');
      }
      if (placement.seat_top !== null) {
        this.scene.add(box(seatSize, [cxy[0], cxy[1], placement.seat_top - seatSize[2] / 2], 0x9c7b5b));
        notes.push(`seat top ${placement.seat_top.toFixed(3)} m`);
      } else notes.push('seat height "contact" not in the log: seat not drawn');
      const armSize = vec3Of(arm.size, [0.3, 0.08, 0.04]);
      placement.armrest_top = [];
      ['r_hand_contact', 'l_hand_contact'].forEach((frame, h) => {
        const s = sphere[frame];
        if (!s) return;
        let top = s.p.z - s.r;
        if (typeof arm.height === 'number') top = arm.height;
        else if (logged.armrest_top) {
          top = logged.armrest_top[h];
          if (h === 0) placement.from_log.push('armrests');
        }
        placement.armrest_top.push(top);
        this.scene.add(box(armSize, [s.p.x, s.p.y, top - armSize[2] / 2], 0x9c7b5b));
      });
      notes.push(`armrests ${placement.armrest_top.map((t) => t.toFixed(3)).join('/')} m`);
    }
    const src = placement.from_log.length ? ` (${placement.from_log.join(', ')} from ${logged.source})` : '';
    $('scene-note').textContent =
      `scene: ${this.info.scenario_file || 'unknown scenario file'}; ${notes.join(', ')}${src}` +
      (this.info.scene_error ? ` — ${this.info.scene_error}` : '');
    return placement;
  }

  buildOverlays() {
    this.arrows = {};
    for (const c of CONTACTS) {
      const a = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 0.1, COLORS.force, 0.06, 0.035);
      a.line.material.linewidth = 2;
      a.visible = false;
      this.arrows[c] = a;
      this.dynamic.add(a);
    }
    this.markers = {};
    const mk = (name, radius, color) => {
      const g = new THREE.Group();
      const ball = new THREE.Mesh(new THREE.SphereGeometry(radius, 24, 16), new THREE.MeshStandardMaterial({ color }));
      const disc = new THREE.Mesh(
        new THREE.RingGeometry(radius * 0.6, radius * 1.4, 32),
        new THREE.MeshBasicMaterial({ color, side: THREE.DoubleSide }),
      );
      const lineGeom = new THREE.BufferGeometry().setAttribute('position', new THREE.Float32BufferAttribute(6, 3));
      const line = new THREE.Line(lineGeom, new THREE.LineBasicMaterial({ color }));
      g.add(ball, disc, line);
      g.userData = { ball, disc, line };
      g.visible = false;
      this.markers[name] = g;
      this.dynamic.add(g);
    };
    mk('com', 0.028, COLORS.com);
    mk('dcm', 0.024, COLORS.dcm);
    mk('vrp', 0.024, COLORS.vrp);
    mk('true_com', 0.016, COLORS.true_com);

    const maxHull = 16;
    const pos = new THREE.Float32BufferAttribute(maxHull * 3, 3);
    const idx = [];
    for (let k = 1; k < maxHull - 1; ++k) idx.push(0, k, k + 1);
    const fill = new THREE.BufferGeometry();
    fill.setAttribute('position', pos);
    fill.setIndex(idx);
    this.support = new THREE.Mesh(
      fill,
      new THREE.MeshBasicMaterial({ color: COLORS.support, transparent: true, opacity: 0.55, side: THREE.DoubleSide }),
    );
    const outlineGeom = new THREE.BufferGeometry().setAttribute('position', pos);
    this.supportOutline = new THREE.LineLoop(outlineGeom, new THREE.LineBasicMaterial({ color: 0xb08a00 }));
    this.dynamic.add(this.support, this.supportOutline);
    // Overlays draw over the robot: the CoM is inside the trunk, the sole forces point up into the legs.
    this.dynamic.traverse((o) => {
      if (!o.material) return;
      o.material.depthTest = false;
      o.material.depthWrite = false;
      o.material.transparent = true;
      o.renderOrder = o === this.support || o === this.supportOutline ? 5 : 10;
    });
  }

  /** Joint positions and base pose of row i (the base source selected). */
  applyPose(i) {
    const r = this.replay;
    for (let j = 0; j < r.jointNames.length; ++j) {
      const v = r.q[j][i];
      if (Number.isFinite(v)) this.robot.joints[r.jointNames[j]].setJointValue(v);
    }
    const b = this.base;
    if (!b) {
      this.robot.position.set(0, 0, 0);
      this.robot.quaternion.identity();
    } else if (b.quat) {
      const q = b.quat.map((c) => c[i]);
      if (q.every(Number.isFinite)) this.robot.quaternion.set(q[0], q[1], q[2], q[3]).normalize();
      const p = b.pos.map((c) => c[i]);
      if (p.every(Number.isFinite)) this.robot.position.set(p[0], p[1], p[2]);
    } else {
      // No recorded orientation: the one that puts the right sole flat with zero yaw.
      this.robot.position.set(0, 0, 0);
      this.robot.quaternion.identity();
      this.robot.updateMatrixWorld(true);
      const qs = new THREE.Quaternion();
      this.robot.links.r_sole.getWorldQuaternion(qs);
      this.robot.quaternion.copy(qs.invert());
      const p = b.pos.map((c) => c[i]);
      if (p.every(Number.isFinite)) this.robot.position.set(p[0], p[1], p[2]);
    }
    this.robot.updateMatrixWorld(true);
  }

  applyOverlays(i) {
    const r = this.replay;
    const wq = new THREE.Quaternion();
    const origin = new THREE.Vector3();
    for (const c of CONTACTS) {
      const a = this.arrows[c];
      const link = this.robot.links[CONTACT_FRAME[c]];
      const src = r.contacts[c].world || r.contacts[c].local;
      const f = src ? new THREE.Vector3(src[0][i], src[1][i], src[2][i]) : null;
      if (!link || !f || ![f.x, f.y, f.z].every(Number.isFinite)) {
        a.visible = false;
        continue;
      }
      link.getWorldPosition(origin);
      if (!r.contacts[c].world) f.applyQuaternion(link.getWorldQuaternion(wq));
      const n = f.length();
      a.visible = n > FORCE_MIN;
      if (!a.visible) continue;
      a.position.copy(origin);
      a.setDirection(f.clone().divideScalar(n));
      a.setLength(Math.max(n * FORCE_SCALE, 0.08), 0.06, 0.035);
    }
    const m = r.markers;
    const valid = !m.valid || m.valid[i] !== 0;
    for (const name of ['com', 'dcm', 'vrp', 'true_com']) {
      const g = this.markers[name];
      const s = m[name];
      const p = s ? [s[0][i], s[1][i], s[2][i]] : null;
      g.visible = !!p && p.every(Number.isFinite) && (valid || name === 'true_com');
      if (!g.visible) continue;
      const { ball, disc, line } = g.userData;
      ball.position.set(p[0], p[1], p[2]);
      disc.position.set(p[0], p[1], 0.003);
      disc.visible = line.visible = name !== 'true_com';
      const lp = line.geometry.attributes.position;
      lp.setXYZ(0, p[0], p[1], p[2]);
      lp.setXYZ(1, p[0], p[1], 0.003);
      lp.needsUpdate = true;
      line.geometry.computeBoundingSphere();
    }
    // Support polygon: the ground footprints of the feet in contact.
    const pts = [];
    for (const c of ['r_sole', 'l_sole']) {
      const flag = r.contacts[c].active;
      const src = r.contacts[c].world || r.contacts[c].local;
      const inContact = flag ? flag[i] !== 0 : src && Math.abs(src[2][i]) > 10;
      if (!inContact) continue;
      const foot = this.robot.links[FOOT_LINK[c]];
      foot.traverse((o) => {
        if (!o.isMesh || o.geometry.type !== 'BoxGeometry') return;
        for (const sx of [-0.5, 0.5]) {
          for (const sy of [-0.5, 0.5]) {
            for (const sz of [-0.5, 0.5]) {
              const v = new THREE.Vector3(sx, sy, sz).applyMatrix4(o.matrixWorld);
              pts.push([v.x, v.y]);
            }
          }
        }
      });
    }
    const hull = convexHull(pts).slice(0, 16);
    const pos = this.support.geometry.attributes.position;
    hull.forEach((h, k) => pos.setXYZ(k, h[0], h[1], 0.0015));
    pos.needsUpdate = true;
    this.support.geometry.setDrawRange(0, Math.max(0, (hull.length - 2) * 3));
    this.supportOutline.geometry.setDrawRange(0, hull.length);
    this.support.geometry.computeBoundingSphere();
    this.supportOutline.geometry.computeBoundingSphere();
    this.support.visible = this.supportOutline.visible = hull.length >= 3;
    this.hullSize = hull.length;
  }

  resize() {
    const el = $('view3d');
    const w = Math.max(1, el.clientWidth);
    const h = Math.max(1, el.clientHeight);
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  setIndex(i) {
    this.index = Math.min(Math.max(0, Math.round(i)), this.replay.rows - 1);
    this.applyPose(this.index);
    this.applyOverlays(this.index);
    this.dirty = true;
  }

  render() {
    this.renderer.render(this.scene, this.camera);
    this.dirty = false;
  }

  /** Screen rectangle (CSS px, relative to the canvas) of the robot and the overlays as now posed. */
  dynamicScreenBox() {
    const bb = new THREE.Box3().setFromObject(this.robot);
    this.dynamic.traverse((o) => {
      if (o.visible && (o.isMesh || o.isLine)) bb.union(new THREE.Box3().setFromObject(o));
    });
    const w = this.renderer.domElement.clientWidth;
    const h = this.renderer.domElement.clientHeight;
    let x0 = Infinity;
    let y0 = Infinity;
    let x1 = -Infinity;
    let y1 = -Infinity;
    for (const sx of [bb.min.x, bb.max.x]) {
      for (const sy of [bb.min.y, bb.max.y]) {
        for (const sz of [bb.min.z, bb.max.z]) {
          const v = new THREE.Vector3(sx, sy, sz).project(this.camera);
          const px = ((v.x + 1) / 2) * w;
          const py = ((1 - v.y) / 2) * h;
          x0 = Math.min(x0, px);
          y0 = Math.min(y0, py);
          x1 = Math.max(x1, px);
          y1 = Math.max(y1, py);
        }
      }
    }
    return { x0, y0, x1, y1 };
  }
}

class Charts {
  constructor(replay, onSeek) {
    this.replay = replay;
    this.t = replay.t0;
    const m = replay.markers;
    // The estimate's axis k, blank where the estimator had no valid estimate yet (it records zeros).
    const ax = (s, k, masked = true) => {
      if (!s) return null;
      if (!masked || !m.valid) return s[k];
      return s[k].map((v, i) => (m.valid[i] !== 0 ? v : NaN));
    };
    const mkSeries = (k) => [
      {},
      { label: 'CoM', stroke: '#ff8c1a', width: 2 },
      { label: 'DCM', stroke: '#2f7dff', width: 2 },
      { label: 'CoM truth', stroke: '#8a8a8a', width: 1, dash: [4, 3] },
    ];
    const dataFor = (k) => decimate(replay.time, [ax(m.com, k), ax(m.dcm, k), ax(m.true_com, k, false)]);
    const sync = uPlot.sync('toro');
    const draw = (u) => this.drawOverlay(u);
    const drawBack = (u) => this.drawPhases(u);
    const opts = (el, k) => ({
      width: el.clientWidth || 400,
      height: 190,
      scales: { x: { time: false } },
      axes: [{ label: 't [s]', size: 36 }, { size: 50 }],
      series: mkSeries(k),
      cursor: { sync: { key: sync.key }, drag: { x: false, y: false } },
      legend: { show: false },
      hooks: { draw: [draw], drawClear: [drawBack] },
    });
    this.plots = [];
    [
      ['chart-x', 0],
      ['chart-z', 2],
    ].forEach(([id, k]) => {
      const el = $(id);
      el.style.height = 'auto';
      const u = new uPlot(opts(el, k), dataFor(k), el);
      this.plots.push(u);
      // Pressing or dragging on a chart moves the replay to that time.
      let down = false;
      const seek = (e) => onSeek(u.posToVal(e.offsetX, 'x'));
      u.over.addEventListener('mousedown', (e) => {
        down = true;
        seek(e);
      });
      u.over.addEventListener('mousemove', (e) => down && seek(e));
      window.addEventListener('mouseup', () => (down = false));
    });
  }

  drawPhases(u) {
    const ctx = u.ctx;
    const { top, height } = u.bbox;
    ctx.save();
    ctx.globalAlpha = 0.12;
    for (const s of this.replay.timeline.segments) {
      const x0 = u.valToPos(s.t0, 'x', true);
      const x1 = u.valToPos(s.t1, 'x', true);
      ctx.fillStyle = PHASE_COLORS[s.phase] || '#999';
      ctx.fillRect(x0, top, x1 - x0, height);
    }
    ctx.restore();
  }

  drawOverlay(u) {
    const ctx = u.ctx;
    const { top, height } = u.bbox;
    ctx.save();
    for (const e of this.replay.timeline.events) {
      const x = u.valToPos(e.t, 'x', true);
      ctx.strokeStyle = e.kind === 'detach' ? '#d94a8c' : '#1d2330';
      ctx.setLineDash([3, 3]);
      ctx.lineWidth = 1;
      ctx.beginPath();
      ctx.moveTo(x, top);
      ctx.lineTo(x, top + height);
      ctx.stroke();
    }
    const x = u.valToPos(this.t, 'x', true);
    ctx.setLineDash([]);
    ctx.strokeStyle = '#e0201b';
    ctx.lineWidth = 2 * (window.devicePixelRatio || 1);
    ctx.beginPath();
    ctx.moveTo(x, top);
    ctx.lineTo(x, top + height);
    ctx.stroke();
    ctx.restore();
  }

  setTime(t) {
    this.t = t;
    for (const u of this.plots) u.redraw(false, false);
  }
}

function buildTimeline(replay, onSeek) {
  const el = $('timeline');
  const span = Math.max(1e-9, replay.tEnd - replay.t0);
  const pct = (t) => `${(((t - replay.t0) / span) * 100).toFixed(3)}%`;
  for (const s of replay.timeline.segments) {
    const d = document.createElement('div');
    d.className = 'seg';
    d.style.left = pct(s.t0);
    d.style.width = `${(((Math.min(s.t1, replay.tEnd) - s.t0) / span) * 100).toFixed(3)}%`;
    d.style.background = PHASE_COLORS[s.phase] || '#999';
    d.textContent = s.phase;
    d.title = `${s.phase}: ${s.t0.toFixed(3)}–${s.t1.toFixed(3)} s`;
    el.appendChild(d);
  }
  // Events of one tick share a mark (the wall's hands detach at the switch).
  const marks = [];
  for (const e of replay.timeline.events) {
    const same = marks.find((m) => Math.abs(m.t - e.t) < 5e-4);
    if (same) same.events.push(e);
    else marks.push({ t: e.t, events: [e] });
  }
  for (const mark of marks) {
    const d = document.createElement('div');
    const kinds = mark.events.map((e) => e.kind);
    d.className = `ev ${kinds.includes('detach') ? 'detach' : kinds[0]}`;
    d.style.left = pct(mark.t);
    d.title = mark.events.map((e) => `${e.label} at ${e.t.toFixed(3)} s`).join('\n');
    const label = document.createElement('span');
    label.textContent = `${kinds.join(' + ')} ${mark.t.toFixed(3)}`;
    d.appendChild(label);
    el.appendChild(d);
  }
  if (!replay.timeline.segments.length) {
    el.textContent = 'no planner.csv: no phase timeline';
  }
  const cursor = document.createElement('div');
  cursor.className = 'cursor';
  el.appendChild(cursor);
  el.addEventListener('click', (ev) => {
    const r = el.getBoundingClientRect();
    onSeek(replay.t0 + ((ev.clientX - r.left) / r.width) * span);
  });
  return (t) => (cursor.style.left = pct(t));
}

function phaseAt(replay, t) {
  for (const s of replay.timeline.segments) if (t >= s.t0 && t < s.t1) return s.phase;
  const last = replay.timeline.segments[replay.timeline.segments.length - 1];
  return last && t >= last.t0 ? last.phase : '—';
}

async function main() {
  const info = await (await fetch('/api/run.json')).json();
  $('run-meta').textContent =
    `${info.run_name} — scenario ${info.scenario || '?'}, bridge ${info.bridge || '?'}, mode ${info.mode || '?'}` +
    (info.exit ? `, launcher exit ${info.exit.code}` : '');
  if (!info.recording.includes('bridge.csv')) throw new Error('recording/bridge.csv missing: not a run folder');
  setStatus('loading recordings…');
  const files = ['bridge.csv', 'estimator.csv', 'planner.csv', 'ground_truth.csv'].filter((f) =>
    info.recording.includes(f),
  );
  const texts = await Promise.all(files.map((f) => fetchText(`/run/recording/${f}`)));
  const tables = {};
  files.forEach((f, k) => (tables[f] = parseCsv(texts[k], `recording/${f}`)));
  const replay = buildReplay(tables);

  setStatus('loading robot…');
  const urdfText = await fetchText('/robot/robot.urdf');
  const manager = new THREE.LoadingManager();
  let pending = false;
  const loaded = new Promise((resolve) => (manager.onLoad = resolve));
  manager.onStart = () => (pending = true);
  const loader = new URDFLoader(manager);
  loader.workingPath = '/robot/';
  loader.packages = (pkg) => `/robot/${pkg}`;
  const robot = loader.parse(urdfText);
  if (pending) await loaded; // meshes (the shipped URDF has primitives only)

  const viewer = new Viewer(info, replay, robot, urdfText);

  const select = $('base-source');
  replay.baseSources.forEach((b, k) => {
    const o = document.createElement('option');
    o.value = String(k);
    o.textContent = b.id === 'truth' ? 'ground truth' : 'estimator';
    select.appendChild(o);
  });
  if (!replay.baseSources.length) {
    const o = document.createElement('option');
    o.textContent = 'none recorded';
    select.appendChild(o);
    select.disabled = true;
  }
  const showBaseNote = () => {
    const note = $('base-note');
    note.textContent = viewer.base ? viewer.base.label : 'no base pose recorded: the pelvis stays at the origin';
    note.classList.toggle('warn', !viewer.base || viewer.base.id !== 'truth');
  };
  showBaseNote();

  const slider = $('slider');
  slider.max = String(replay.rows - 1);
  let charts = null;
  let timelineCursor = null;
  const readout = $('readout');
  const fmt = (s, i) => (s ? s.map((c) => (Number.isFinite(c[i]) ? c[i].toFixed(3) : '—')).join(', ') : '—');
  const update = () => {
    const i = viewer.index;
    const t = replay.time[i];
    slider.value = String(i);
    $('time').textContent = `t = ${t.toFixed(3)} s  (tick ${replay.ticks[i]})`;
    if (charts) charts.setTime(t);
    if (timelineCursor) timelineCursor(t);
    const m = replay.markers;
    const f = CONTACTS.map((c) => {
      const s = replay.contacts[c].world || replay.contacts[c].local;
      return s ? `${c} ${Math.hypot(s[0][i], s[1][i], s[2][i]).toFixed(0)}` : `${c} —`;
    });
    readout.innerHTML = '';
    for (const [k, v] of [
      ['phase', phaseAt(replay, t)],
      ['CoM [m]', fmt(m.com, i)],
      ['DCM [m]', fmt(m.dcm, i)],
      ['VRP [m]', fmt(m.vrp, i)],
      ['|f| [N]', f.join(', ')],
      ['safe_reason', replay.safeReason ? String(replay.safeReason[i]) : '—'],
    ]) {
      const tr = readout.insertRow();
      tr.insertCell().textContent = k;
      tr.insertCell().textContent = v;
    }
  };
  const seekIndex = (i) => {
    viewer.setIndex(i);
    update();
  };
  const seekTime = (t) => seekIndex(indexAtTime(replay.time, t));
  select.addEventListener('change', () => {
    viewer.base = replay.baseSources[Number(select.value)] || null;
    showBaseNote();
    seekIndex(viewer.index);
  });
  slider.addEventListener('input', () => seekIndex(Number(slider.value)));
  charts = new Charts(replay, seekTime);
  timelineCursor = buildTimeline(replay, seekTime);

  const playButton = $('play');
  let simTime = replay.t0;
  const setPlaying = (on) => {
    viewer.playing = on;
    playButton.textContent = on ? '❚❚' : '▶';
    if (on && viewer.index >= replay.rows - 1) seekIndex(0);
    simTime = replay.time[viewer.index];
  };
  playButton.addEventListener('click', () => setPlaying(!viewer.playing));
  $('speed').addEventListener('change', (e) => (viewer.speed = Number(e.target.value)));
  window.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'SELECT') return;
    if (e.code === 'Space') {
      e.preventDefault();
      setPlaying(!viewer.playing);
    } else if (e.code === 'ArrowRight') seekIndex(viewer.index + 1);
    else if (e.code === 'ArrowLeft') seekIndex(viewer.index - 1);
  });
  let last = null;
  const frame = (now) => {
    if (viewer.playing && last !== null) {
      simTime += ((now - last) / 1000) * viewer.speed;
      if (simTime >= replay.tEnd) {
        simTime = replay.tEnd;
        setPlaying(false);
      }
      seekIndex(indexAtTime(replay.time, simTime));
    }
    last = now;
    if (viewer.dirty) viewer.render();
    requestAnimationFrame(frame);
  };

  seekIndex(0);
  viewer.render();
  requestAnimationFrame(frame);

  // The handle the headless test (test/viewer_test.mjs) drives; also handy from the browser console.
  window.viewer = {
    jointNames: viewer.jointNames,
    recordedJoints: replay.jointNames,
    rows: replay.rows,
    tickOf: (row) => replay.ticks[row],
    t0: replay.t0,
    tEnd: replay.tEnd,
    timeline: replay.timeline,
    baseSources: replay.baseSources.map((b) => b.id),
    get baseSource() {
      return viewer.base ? viewer.base.id : null;
    },
    placement: viewer.placement,
    /** Seeks to time t [s] and renders at once; returns the row shown. */
    seek(t) {
      seekTime(t);
      viewer.render();
      return viewer.index;
    },
    setBaseSource(id) {
      const k = replay.baseSources.findIndex((b) => b.id === id);
      if (k < 0) throw new Error(`no base source '${id}'`);
      select.value = String(k);
      select.dispatchEvent(new Event('change'));
      viewer.render();
    },
    /** The pelvis position and the right sole's world orientation (x, y, z, w) as now shown. */
    pose() {
      const q = new THREE.Quaternion();
      viewer.robot.links.r_sole.getWorldQuaternion(q);
      return { base: viewer.robot.position.toArray(), r_sole_quat: q.toArray(), row: viewer.index };
    },
    visibleArrows: () => CONTACTS.filter((c) => viewer.arrows[c].visible),
    supportHullSize: () => viewer.hullSize,
    dynamicScreenBox: () => viewer.dynamicScreenBox(),
    setPlaying,
    get row() {
      return viewer.index;
    },
  };
  setStatus(`ready: ${replay.rows} rows, ${replay.t0.toFixed(3)}–${replay.tEnd.toFixed(3)} s`);
  window.__viewerReady = true;
}

main().catch((e) => {
  setStatus(`error: ${e.message}`, true);
  window.__viewerError = e.message;
  console.error(e);
});
