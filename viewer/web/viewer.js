// faep viewer: draws a planning session's messages (viewer/README.md, "Wire format") with three.js:
// occupied voxels by height, frontier clusters, viewpoints with yaw, global and refined tours,
// the trajectory, the flown path, the vehicle and its camera frustum; live numbers in the panel.
// Live pages read a WebSocket; the run report replays a recorded snapshot through the same code.
(function () {
  'use strict';

  const COLORS = { tour: 0xff8c00, refined: 0xd000d0, traj: 0x00a040, flown: 0x202020, vp: 0x1060ff, vehicle: 0xe02020 };

  function heightColor(f, out) {  // f in [0, 1]: blue -> teal -> yellow -> red
    const stops = [[0.19, 0.31, 0.78], [0.19, 0.69, 0.63], [0.78, 0.75, 0.19], [0.82, 0.25, 0.13]];
    const x = Math.min(Math.max(f, 0), 1) * (stops.length - 1), i = Math.min(Math.floor(x), stops.length - 2), t = x - i;
    for (let k = 0; k < 3; ++k) out[k] = stops[i][k] * (1 - t) + stops[i + 1][k] * t;
    return out;
  }

  // Growable point cloud keyed by voxel index (swap-remove keeps the buffer dense).
  class PointSet {
    constructor(scene, size, opacity) {
      this.cap = 1024; this.n = 0; this.slot = new Map(); this.keys = [];
      this.geom = new THREE.BufferGeometry();
      this.alloc(this.cap);
      const mat = new THREE.PointsMaterial({ size: size, vertexColors: THREE.VertexColors, sizeAttenuation: true,
                                              transparent: opacity < 1, opacity: opacity });
      this.points = new THREE.Points(this.geom, mat);
      this.points.frustumCulled = false;
      scene.add(this.points);
    }
    alloc(cap) {
      const pos = new Float32Array(cap * 3), col = new Float32Array(cap * 3);
      if (this.pos) { pos.set(this.pos.subarray(0, this.n * 3)); col.set(this.col.subarray(0, this.n * 3)); }
      this.pos = pos; this.col = col; this.cap = cap;
      this.geom.setAttribute('position', new THREE.BufferAttribute(pos, 3));
      this.geom.setAttribute('color', new THREE.BufferAttribute(col, 3));
    }
    add(key, x, y, z, c) {
      if (this.slot.has(key)) return;
      if (this.n === this.cap) this.alloc(this.cap * 2);
      const i = this.n++;
      this.slot.set(key, i); this.keys[i] = key;
      this.pos.set([x, y, z], i * 3); this.col.set(c, i * 3);
    }
    remove(key) {
      const i = this.slot.get(key);
      if (i === undefined) return;
      const last = --this.n;
      if (i !== last) {
        this.pos.copyWithin(i * 3, last * 3, last * 3 + 3); this.col.copyWithin(i * 3, last * 3, last * 3 + 3);
        this.keys[i] = this.keys[last]; this.slot.set(this.keys[i], i);
      }
      this.slot.delete(key); this.keys.length = this.n;
    }
    clear() { this.n = 0; this.slot.clear(); this.keys = []; }
    commit() {
      this.geom.attributes.position.needsUpdate = true; this.geom.attributes.color.needsUpdate = true;
      this.geom.setDrawRange(0, this.n);
    }
  }

  function readVarint(bytes, pos) {
    let v = 0, mul = 1, b;
    do { b = bytes[pos.i++]; v += (b & 0x7f) * mul; mul *= 128; } while (b & 0x80);
    return v;
  }
  function readIndices(bytes, pos) {
    const n = readVarint(bytes, pos), out = new Array(n);
    let prev = 0;
    for (let k = 0; k < n; ++k) { prev += readVarint(bytes, pos); out[k] = prev; }
    return out;
  }
  function line(scene, color, width) {
    const l = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: color, linewidth: width || 1 }));
    l.frustumCulled = false; scene.add(l); return l;
  }
  function setLine(l, pts) {
    const a = new Float32Array(pts.length * 3);
    pts.forEach((p, i) => a.set([p[0], p[1], p[2]], i * 3));
    l.geometry.dispose(); l.geometry = new THREE.BufferGeometry();
    l.geometry.setAttribute('position', new THREE.BufferAttribute(a, 3));
  }
  function segments(scene, color) {
    const s = new THREE.LineSegments(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: color }));
    s.frustumCulled = false; scene.add(s); return s;
  }
  // Arrows of poses [x, y, z, yaw]: a segment of length len along the yaw.
  function setArrows(s, poses, len) {
    const a = new Float32Array(poses.length * 6);
    poses.forEach((p, i) => a.set([p[0], p[1], p[2], p[0] + len * Math.cos(p[3]), p[1] + len * Math.sin(p[3]), p[2]], i * 6));
    s.geometry.dispose(); s.geometry = new THREE.BufferGeometry();
    s.geometry.setAttribute('position', new THREE.BufferAttribute(a, 3));
  }
  function fmt(v, d) { return v === undefined || v === null ? '–' : Number(v).toFixed(d); }

  class FaepViewer {
    constructor(root) {
      this.root = root; this.view = root.querySelector('.view'); this.panel = root.querySelector('.panel');
      // Counts the page exposes on #stats (data-*): current ones, and the most frontiers and viewpoints seen.
      this.counts = { messages: 0, bytes: 0, voxels: 0, frontiers: 0, frontierCells: 0, viewpoints: 0, trajectories: 0, flown: 0,
                      frontiersSeen: 0, viewpointsSeen: 0 };
      this.showCeiling = false; this.layers = [];
      this.hello = null; this.live = null; this.flown = []; this.trajIds = new Set(); this.dirty = true;
      this.buildPanel();
      try {
        this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
        this.renderer.localClippingEnabled = true;
      } catch (e) {
        this.renderer = null;
        this.message('WebGL is not available in this browser: ' + e.message);
      }
      this.scene = new THREE.Scene();
      this.scene.background = new THREE.Color(0xffffff);
      this.camera = new THREE.PerspectiveCamera(50, 1, 0.05, 500);
      this.camera.up.set(0, 0, 1);
      if (this.renderer) {
        this.view.appendChild(this.renderer.domElement);
        this.controls = new THREE.OrbitControls(this.camera, this.renderer.domElement);
        this.controls.addEventListener('change', () => { this.dirty = true; });
      }
      window.addEventListener('resize', () => this.resize());
      this.resize();
      const loop = () => { this.render(); requestAnimationFrame(loop); };
      requestAnimationFrame(loop);
    }
    message(text) {
      let m = this.view.querySelector('.msg');
      if (!m) { m = document.createElement('div'); m.className = 'msg'; this.view.appendChild(m); }
      m.textContent = text;
    }
    buildPanel() {
      this.panel.innerHTML =
        '<h1>faep <span class="sess"></span></h1><div class="status">connecting…</div>' +
        '<dl id="stats" class="stats">' +
        '<dt>time</dt><dd data-k="t">–</dd><dt>explored</dt><dd data-k="explored">–</dd>' +
        '<dt>coverage</dt><dd data-k="coverage">–</dd><dt>speed</dt><dd data-k="speed">–</dd>' +
        '<dt>yaw rate</dt><dd data-k="yawrate">–</dd><dt>frontiers</dt><dd data-k="frontiers">–</dd>' +
        '<dt>occupied voxels</dt><dd data-k="voxels">–</dd><dt>replans</dt><dd data-k="replans">–</dd>' +
        '<dt>trajectories</dt><dd data-k="trajectories">–</dd></dl>' +
        '<label class="opt"><input type="checkbox" class="ceiling"> show the ceiling</label>' +
        '<b>last plan (ms)</b><table class="stages"></table>' +
        '<div class="legend"><b>legend</b>' +
        '<div><span class="sw ramp"></span>occupied, by height</div>' +
        '<div><span class="sw" style="background:#2ca02c;opacity:.6"></span>frontier clusters (grey: dormant)</div>' +
        '<div><span class="sw" style="background:#1060ff"></span>viewpoints with yaw</div>' +
        '<div><span class="sw" style="background:#ff8c00"></span>global tour</div>' +
        '<div><span class="sw" style="background:#d000d0"></span>refined local tour</div>' +
        '<div><span class="sw" style="background:#00a040"></span>current trajectory</div>' +
        '<div><span class="sw" style="background:#202020"></span>flown path</div>' +
        '<div><span class="sw" style="background:#e02020"></span>vehicle, camera frustum</div></div>';
      this.stats = this.panel.querySelector('#stats');
      this.panel.querySelector('.ceiling').addEventListener('change', e => { this.showCeiling = e.target.checked; this.updateClip(); });
    }
    // Ceiling slabs (a layer above mid-height whose voxels cover over 30 % of the box's cells) hide
    // the rooms from above: voxels from the lowest such layer up are clipped unless shown.
    updateClip() {
      if (!this.hello) return;
      const h = this.hello, r = h.resolution_m, b = h.box;
      const cells = (b.max_m[0] - b.min_m[0]) * (b.max_m[1] - b.min_m[1]) / (r * r), mid = (b.min_m[2] + b.max_m[2]) / 2;
      let cut = Infinity;
      this.layers.forEach((n, z) => {
        const zc = h.origin_m[2] + (z + 0.5) * r;
        if (zc > mid && n > 0.3 * cells) cut = Math.min(cut, zc - r / 2);
      });
      this.ceilingZ = cut;
      this.clip.constant = this.showCeiling || !isFinite(cut) ? 1e6 : cut;
      this.dirty = true;
    }
    setStat(k, text) { const e = this.stats.querySelector('[data-k="' + k + '"]'); if (e) e.textContent = text; }
    updateCounts() {
      const d = this.stats.dataset, c = this.counts;
      d.messages = c.messages; d.bytes = c.bytes; d.voxels = c.voxels; d.frontiers = c.frontiers;
      d.frontierCells = c.frontierCells; d.viewpoints = c.viewpoints; d.trajectories = c.trajectories; d.flown = c.flown;
      c.frontiersSeen = Math.max(c.frontiersSeen, c.frontiers); c.viewpointsSeen = Math.max(c.viewpointsSeen, c.viewpoints);
      d.frontiersSeen = c.frontiersSeen; d.viewpointsSeen = c.viewpointsSeen;
    }
    resize() {
      const w = Math.max(this.view.clientWidth, 100), h = Math.max(this.view.clientHeight, 100);
      this.camera.aspect = w / h; this.camera.updateProjectionMatrix();
      if (this.renderer) this.renderer.setSize(w, h);
      this.dirty = true;
    }
    render() {
      if (!this.renderer || !this.dirty) return;
      this.dirty = false;
      this.renderer.render(this.scene, this.camera);
    }
    toWorld(lin) {
      const h = this.hello, nz = h.size[2], ny = h.size[1];
      const x = Math.floor(lin / (ny * nz)), rest = lin - x * ny * nz, y = Math.floor(rest / nz), z = rest - y * nz;
      const r = h.resolution_m, o = h.origin_m;
      return [o[0] + (x + 0.5) * r, o[1] + (y + 0.5) * r, o[2] + (z + 0.5) * r];
    }

    onMessage(data) {
      this.counts.messages++;
      if (typeof data === 'string') { this.counts.bytes += data.length; this.onText(JSON.parse(data)); }
      else { this.counts.bytes += data.byteLength; this.onBinary(new Uint8Array(data)); }
      this.updateCounts(); this.dirty = true;
    }
    onText(m) {
      if (m.type === 'hello') this.onHello(m);
      else if (m.type === 'plan') this.onPlan(m);
      else if (m.type === 'live') this.onLive(m);
    }
    onHello(h) {
      this.hello = h;
      this.panel.querySelector('.sess').textContent = h.scene + ' · ' + h.planner;
      const s = this.scene, r = h.resolution_m, b = h.box;
      while (s.children.length) s.remove(s.children[0]);
      this.clip = new THREE.Plane(new THREE.Vector3(0, 0, -1), 1e6);  // keeps z <= constant
      this.layers = new Array(h.size[2]).fill(0);
      this.voxels = new PointSet(s, r * 1.5, 1);
      this.voxels.points.material.clippingPlanes = [this.clip];
      this.frontierPts = new PointSet(s, r * 1.3, 0.6);
      this.zmin = b.min_m[2]; this.zmax = b.max_m[2];
      const box = new THREE.Box3(new THREE.Vector3(...b.min_m), new THREE.Vector3(...b.max_m));
      s.add(new THREE.Box3Helper(box, 0xb0b0b0));
      const size = Math.max(b.max_m[0] - b.min_m[0], b.max_m[1] - b.min_m[1]);
      const grid = new THREE.GridHelper(Math.ceil(size) + 2, Math.ceil(size) + 2, 0xd0d0d0, 0xe8e8e8);
      grid.rotation.x = Math.PI / 2;
      grid.position.set((b.min_m[0] + b.max_m[0]) / 2, (b.min_m[1] + b.max_m[1]) / 2, b.min_m[2] - 0.01);
      s.add(grid);
      this.vpPts = new THREE.Points(new THREE.BufferGeometry(), new THREE.PointsMaterial({ color: COLORS.vp, size: 0.15 }));
      this.vpPts.frustumCulled = false; s.add(this.vpPts);
      this.vpArrows = segments(s, COLORS.vp);
      this.tour = line(s, COLORS.tour); this.refined = line(s, COLORS.refined); this.refinedArrows = segments(s, COLORS.refined);
      this.traj = line(s, COLORS.traj); this.flownLine = line(s, COLORS.flown);
      this.vehicle = this.makeVehicle(h.camera); s.add(this.vehicle);
      const c = [(b.min_m[0] + b.max_m[0]) / 2, (b.min_m[1] + b.max_m[1]) / 2, b.min_m[2]];
      this.camera.position.set(c[0] - 0.2 * size, c[1] - 0.9 * size, c[2] + 0.9 * size);
      if (this.controls) { this.controls.target.set(c[0], c[1], c[2]); this.controls.update(); }
      this.camera.lookAt(c[0], c[1], c[2]);
      this.flown = []; this.trajIds.clear();
      Object.assign(this.counts, { voxels: 0, frontiers: 0, frontierCells: 0, viewpoints: 0, trajectories: 0, flown: 0 });
    }
    makeVehicle(cam) {
      const g = new THREE.Group();
      const body = new THREE.Mesh(new THREE.ConeBufferGeometry(0.15, 0.4, 12), new THREE.MeshBasicMaterial({ color: COLORS.vehicle }));
      body.rotation.z = -Math.PI / 2; g.add(body);  // the cone's tip along +x (the heading)
      const L = Math.min(cam.max_range_m, 1.5), w = L * Math.tan(cam.left_half_angle_rad), t = L * Math.tan(cam.top_half_angle_rad);
      const c = [[L, w, t], [L, -w, t], [L, -w, -t], [L, w, -t]], a = [];
      for (let i = 0; i < 4; ++i) { a.push(0, 0, 0, ...c[i]); a.push(...c[i], ...c[(i + 1) % 4]); }
      const fr = new THREE.BufferGeometry();
      fr.setAttribute('position', new THREE.BufferAttribute(new Float32Array(a), 3));
      g.add(new THREE.LineSegments(fr, new THREE.LineBasicMaterial({ color: COLORS.vehicle })));
      return g;
    }
    onBinary(bytes) {
      if (!this.hello) return;
      const pos = { i: 1 };
      if (bytes[0] === 1) {
        const reset = (bytes[pos.i++] & 1) !== 0;
        if (reset) { this.voxels.clear(); this.layers.fill(0); }
        const added = readIndices(bytes, pos), removed = readIndices(bytes, pos), c = [0, 0, 0], nz = this.hello.size[2];
        for (const lin of removed) if (this.voxels.slot.has(lin)) { this.voxels.remove(lin); this.layers[lin % nz]--; }
        const span = Math.max(this.zmax - this.zmin, 0.1);
        for (const lin of added) {
          const p = this.toWorld(lin);
          if (!this.voxels.slot.has(lin)) this.layers[lin % nz]++;
          this.voxels.add(lin, p[0], p[1], p[2], heightColor((p[2] - this.zmin) / span, c));
        }
        this.voxels.commit();
        this.updateClip();
        this.counts.voxels = this.voxels.n;
      } else if (bytes[0] === 2) {
        this.frontierPts.clear();
        const n = readVarint(bytes, pos);
        let active = 0;
        for (let k = 0; k < n; ++k) {
          const uid = readVarint(bytes, pos), isActive = bytes[pos.i++] !== 0, cells = readIndices(bytes, pos);
          const col = new THREE.Color();
          if (isActive) { col.setHSL(((uid * 0.618034) % 1 + 1) % 1, 0.75, 0.5); ++active; } else col.setRGB(0.6, 0.6, 0.6);
          const c = [col.r, col.g, col.b];
          for (const lin of cells) { const p = this.toWorld(lin); this.frontierPts.add(lin, p[0], p[1], p[2], c); }
        }
        this.frontierPts.commit();
        this.counts.frontiers = active; this.counts.frontierCells = this.frontierPts.n;
      }
    }
    onPlan(m) {
      if (!this.hello) return;
      const vps = m.viewpoints.map(v => [v[1], v[2], v[3], v[4]]);
      const a = new Float32Array(vps.length * 3);
      vps.forEach((p, i) => a.set([p[0], p[1], p[2]], i * 3));
      this.vpPts.geometry.dispose(); this.vpPts.geometry = new THREE.BufferGeometry();
      this.vpPts.geometry.setAttribute('position', new THREE.BufferAttribute(a, 3));
      setArrows(this.vpArrows, vps, 0.5);
      const start = this.live ? [this.live.pose] : [];
      setLine(this.tour, start.concat(m.tour || []));
      setLine(this.refined, start.concat(m.refined || []));
      setArrows(this.refinedArrows, m.refined || [], 0.4);
      setLine(this.traj, m.trajectory || []);
      if ((m.trajectory || []).length > 0) this.trajIds.add(m.trajectory_id);
      this.counts.viewpoints = vps.length; this.counts.trajectories = this.trajIds.size;
      this.setStat('trajectories', this.trajIds.size);
    }
    onLive(m) {
      if (!this.hello) return;
      this.live = m;
      for (const p of m.flown || []) this.flown.push([p[1], p[2], p[3]]);
      if ((m.flown || []).length) setLine(this.flownLine, this.flown);
      this.counts.flown = this.flown.length;
      const p = m.pose;
      this.vehicle.position.set(p[0], p[1], p[2]); this.vehicle.rotation.z = p[3];
      this.setStat('t', fmt(m.t_s, 1) + ' s');
      this.setStat('explored', fmt(m.explored_m3, 1) + ' m³');
      this.setStat('coverage', m.coverage === undefined ? 'not known' : fmt(100 * m.coverage, 1) + ' %');
      this.setStat('speed', fmt(m.speed_mps, 2) + ' m/s');
      this.setStat('yawrate', fmt(m.yaw_rate_radps, 2) + ' rad/s');
      this.setStat('frontiers', m.frontiers);
      this.setStat('voxels', m.occupied_voxels);
      this.setStat('replans', m.replans);
      if (m.stage_ms) {
        const keys = ['frontier', 'viewpoints', 'cost_matrix', 'tour', 'refine', 'global', 'esdf', 'trajectory', 'heading', 'total'];
        const rows = keys.filter(k => m.stage_ms[k] !== undefined).map(k => '<tr><td>' + k + '</td><td>' + fmt(m.stage_ms[k], 2) + '</td></tr>');
        this.panel.querySelector('.stages').innerHTML = rows.join('');
      }
      this.panel.querySelector('.status').textContent = m.termination ? 'finished: ' + m.termination : (this.ws ? 'live' : 'final state');
    }

    connect() {
      const q = new URLSearchParams(location.search), params = new URLSearchParams();
      if (q.get('session')) params.set('session', q.get('session'));
      if (q.get('token')) params.set('token', q.get('token'));
      const url = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws?' + params.toString();
      const ws = new WebSocket(url);
      ws.binaryType = 'arraybuffer';
      this.ws = ws;
      ws.onmessage = ev => this.onMessage(ev.data);
      ws.onopen = () => { this.panel.querySelector('.status').textContent = 'live'; };
      ws.onclose = () => {
        const st = this.panel.querySelector('.status');
        if (!/finished/.test(st.textContent)) st.textContent = 'disconnected';
      };
    }
    // Replays recorded messages: [{text: "..."} | {bin: "<base64>"}].
    replay(messages) {
      for (const m of messages) {
        if (m.text !== undefined) this.onMessage(m.text);
        else {
          const s = atob(m.bin), b = new Uint8Array(s.length);
          for (let i = 0; i < s.length; ++i) b[i] = s.charCodeAt(i);
          this.onMessage(b.buffer);
        }
      }
    }
  }

  window.FaepViewer = FaepViewer;
  document.addEventListener('DOMContentLoaded', () => {
    const root = document.getElementById('faep-viewer');
    if (!root) return;
    if (typeof THREE === 'undefined') {
      root.querySelector('.view').textContent = 'three.js did not load (the server serves it from Debian\'s libjs-three).';
      return;
    }
    const v = new FaepViewer(root);
    window.faepViewer = v;
    if (document.body.dataset.mode === 'live') v.connect();
    else if (window.FAEP_SNAPSHOT) v.replay(window.FAEP_SNAPSHOT);
  });
})();
