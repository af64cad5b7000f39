// faep report.html: metrics, the floor-plan map (height-coded obstacles between floor and ceiling,
// flown path by time, start/end, final frontiers and viewpoints, metre axes, scale bar, legend),
// speed / acceleration / yaw rate against the limits, stage timings per plan, explored volume and
// coverage over time. Reads window.FAEP_REPORT; sets #report-status data-* when drawn.
(function () {
  'use strict';
  const D = window.FAEP_REPORT, R = D.report;
  const $ = id => document.getElementById(id);
  const fmt = v => typeof v === 'number' ? (Number.isInteger(v) ? String(v) : v.toFixed(3)) : String(v);
  const PALETTE = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2', '#17becf', '#7f7f7f'];

  function heightRGB(f) {  // the 3D view's height ramp
    const s = [[48, 80, 200], [48, 176, 160], [200, 192, 48], [208, 64, 32]];
    const x = Math.min(Math.max(f, 0), 1) * 3, i = Math.min(Math.floor(x), 2), t = x - i;
    return s[i].map((c, k) => Math.round(c * (1 - t) + s[i + 1][k] * t));
  }
  function timeColor(f) { return 'hsl(' + (240 - 240 * f) + ',90%,42%)'; }

  function metrics() {
    const keys = ['scene', 'planner', 'seed', 'termination', 'exploration_time_s', 'flight_distance_m', 'explored_volume_m3',
      'coverage_ratio', 'collisions', 'replans', 'late_plans', 'stops', 'max_speed_mps', 'max_acc_mps2', 'max_yaw_rate_radps',
      'wall_time_s', 'realtime_factor'];
    $('metrics').innerHTML = keys.filter(k => R[k] !== undefined).map(k => '<tr><th>' + k + '</th><td>' + fmt(R[k]) + '</td></tr>').join('');
    const L = D.limits, notes = [];
    if (L && R.max_acc_mps2 > 1.1 * L.max_acc_mps2)
      notes.push('max_acc_mps2 ' + R.max_acc_mps2.toFixed(1) + ' exceeds the planner limit ' + L.max_acc_mps2 +
                 ' m/s²: it is measured on the flown path frame to frame, and a stop (' + R.stops +
                 ' in this run) or a late plan joined with a jump changes the velocity within one frame.');
    $('notes').textContent = notes.join(' ');
    $('stages').innerHTML = '<tr><th>stage</th><th>mean</th><th>p95</th><th>max</th><th>count</th></tr>' +
      Object.entries(R.stage_ms).map(([k, s]) => '<tr><td>' + k + '</td><td>' + s.mean.toFixed(2) + '</td><td>' + s.p95.toFixed(2) +
        '</td><td>' + s.max.toFixed(2) + '</td><td>' + s.count + '</td></tr>').join('');
  }

  function niceStep(range, n) {
    const raw = range / n, p = Math.pow(10, Math.floor(Math.log10(raw))), m = raw / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  function floorPlan() {
    const g = D.plan, c = $('map'), ctx = c.getContext('2d');
    const scale = Math.max(2, Math.min(8, Math.floor(760 / g.nx))), L = 48, T = 12, W = g.nx * scale, H = g.ny * scale;
    c.width = L + W + 16; c.height = T + H + 70;
    const img = ctx.createImageData(g.nx, g.ny), layers = Math.max(1, Math.round((g.z_hi - g.z_lo) / g.res));
    for (let i = 0; i < g.cells.length; ++i) {
      const v = g.cells.charCodeAt(i) - 48;
      const rgb = v === 0 ? [225, 225, 225] : v === 1 ? [255, 255, 255] : heightRGB((v - 2 + 0.5) / layers);
      img.data.set([rgb[0], rgb[1], rgb[2], 255], 4 * i);
    }
    const off = document.createElement('canvas'); off.width = g.nx; off.height = g.ny; off.getContext('2d').putImageData(img, 0, 0);
    ctx.imageSmoothingEnabled = false; ctx.drawImage(off, L, T, W, H);
    ctx.strokeStyle = '#888'; ctx.strokeRect(L, T, W, H);
    const x0 = D.box.min[0], y1 = D.box.max[1], s = scale / g.res;
    const px = x => L + (x - x0) * s, py = y => T + (y1 - y) * s;
    // Frontier cells and viewpoints (final state).
    (D.frontiers || []).forEach((f, k) => {
      ctx.fillStyle = PALETTE[k % PALETTE.length];
      for (let i = 0; i + 1 < f.length; i += 2) ctx.fillRect(px(f[i]) - 2, py(f[i + 1]) - 2, 4, 4);
    });
    ctx.strokeStyle = '#1060ff'; ctx.fillStyle = '#1060ff'; ctx.lineWidth = 2;
    for (const v of D.viewpoints || []) {
      ctx.beginPath(); ctx.arc(px(v[0]), py(v[1]), 4, 0, 2 * Math.PI); ctx.fill();
      ctx.beginPath(); ctx.moveTo(px(v[0]), py(v[1])); ctx.lineTo(px(v[0] + 0.6 * Math.cos(v[3])), py(v[1] + 0.6 * Math.sin(v[3]))); ctx.stroke();
    }
    // Flown path by time, start and end.
    const P = D.path, tEnd = P.length ? Math.max(P[P.length - 1][2], 1e-6) : 1;
    ctx.lineWidth = 2;
    for (let i = 1; i < P.length; ++i) {
      ctx.strokeStyle = timeColor(P[i][2] / tEnd); ctx.beginPath();
      ctx.moveTo(px(P[i - 1][0]), py(P[i - 1][1])); ctx.lineTo(px(P[i][0]), py(P[i][1])); ctx.stroke();
    }
    if (P.length) {
      ctx.fillStyle = '#00a000'; ctx.strokeStyle = '#000'; ctx.lineWidth = 1;
      ctx.beginPath(); ctx.arc(px(P[0][0]), py(P[0][1]), 6, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
      const e = P[P.length - 1]; ctx.fillStyle = '#d00000';
      ctx.fillRect(px(e[0]) - 6, py(e[1]) - 6, 12, 12); ctx.strokeRect(px(e[0]) - 6, py(e[1]) - 6, 12, 12);
    }
    // Metre axes.
    ctx.fillStyle = '#222'; ctx.strokeStyle = '#222'; ctx.font = '11px sans-serif'; ctx.lineWidth = 1;
    const step = niceStep(D.box.max[0] - D.box.min[0], 8);
    ctx.textAlign = 'center';
    for (let x = Math.ceil(x0 / step) * step; x <= D.box.max[0] + 1e-9; x += step) {
      ctx.beginPath(); ctx.moveTo(px(x), T + H); ctx.lineTo(px(x), T + H + 4); ctx.stroke(); ctx.fillText(x.toFixed(0), px(x), T + H + 15);
    }
    ctx.fillText('x (m)', L + W / 2, T + H + 28);
    ctx.textAlign = 'right';
    for (let y = Math.ceil(D.box.min[1] / step) * step; y <= y1 + 1e-9; y += step) {
      ctx.beginPath(); ctx.moveTo(L - 4, py(y)); ctx.lineTo(L, py(y)); ctx.stroke(); ctx.fillText(y.toFixed(0), L - 6, py(y) + 4);
    }
    ctx.save(); ctx.translate(12, T + H / 2); ctx.rotate(-Math.PI / 2); ctx.textAlign = 'center'; ctx.fillText('y (m)', 0, 0); ctx.restore();
    // Scale bar and time colour bar.
    const bar = niceStep(D.box.max[0] - D.box.min[0], 4), by = T + H + 48;
    ctx.fillRect(L, by, bar * s, 4); ctx.textAlign = 'left'; ctx.fillText(bar + ' m', L + bar * s + 6, by + 6);
    const cx = L + W - 220;
    for (let i = 0; i < 160; ++i) { ctx.fillStyle = timeColor(i / 159); ctx.fillRect(cx + i, by - 2, 1, 10); }
    ctx.fillStyle = '#222'; ctx.textAlign = 'right'; ctx.fillText('0 s', cx - 4, by + 7);
    ctx.textAlign = 'left'; ctx.fillText(tEnd.toFixed(0) + ' s flown', cx + 164, by + 7);
    // Height legend.
    const hl = $('height-legend');
    hl.innerHTML = '';
    for (let k = 0; k < 5; ++k) {
      const f = (k + 0.5) / 5, rgb = heightRGB(f), z = g.z_lo + f * (g.z_hi - g.z_lo);
      hl.innerHTML += '<span class="sw" style="background:rgb(' + rgb.join(',') + ')"></span>' + z.toFixed(1) + ' m ';
    }
    $('map-caption').textContent = 'Obstacles are the highest occupied voxel of each column between ' + g.z_lo.toFixed(2) + ' m and ' +
      g.z_hi.toFixed(2) + ' m (floor and ceiling left out); ' + (100 * g.obstacle_fraction).toFixed(1) + ' % of the columns hold one.';
  }

  // Line plot of series [{name, color, pts: [[x, y]]}] with optional horizontal limit lines.
  function plot(canvas, series, opts) {
    const ctx = canvas.getContext('2d'), L = 56, T = 18, W = canvas.width - L - 16, H = canvas.height - T - 34;
    const xs = series.flatMap(s => s.pts.map(p => p[0])), ys = series.flatMap(s => s.pts.map(p => p[1]));
    const xmax = Math.max(...xs, 1e-6), ymax = opts.ymax || Math.max(...ys, ...(opts.limits || []).map(l => l.y * 1.1), 1e-6) * 1.05;
    const X = x => L + W * x / xmax, Y = y => T + H - H * Math.min(y, ymax) / ymax;
    ctx.fillStyle = '#222'; ctx.strokeStyle = '#bbb'; ctx.font = '11px sans-serif'; ctx.strokeRect(L, T, W, H);
    const ys_ = niceStep(ymax, 4), xs_ = niceStep(xmax, 8);
    ctx.textAlign = 'right';
    for (let y = 0; y <= ymax + 1e-9; y += ys_) ctx.fillText(+y.toFixed(3) + '', L - 4, Y(y) + 4);
    ctx.textAlign = 'center';
    for (let x = 0; x <= xmax + 1e-9; x += xs_) ctx.fillText(+x.toFixed(1) + '', X(x), T + H + 14);
    ctx.fillText(opts.xlabel, L + W / 2, T + H + 28);
    ctx.textAlign = 'left'; ctx.fillText(opts.ylabel, L, T - 5);
    for (const l of opts.limits || []) {
      ctx.strokeStyle = '#d00'; ctx.setLineDash([5, 4]); ctx.beginPath(); ctx.moveTo(L, Y(l.y)); ctx.lineTo(L + W, Y(l.y)); ctx.stroke();
      ctx.setLineDash([]); ctx.fillStyle = '#d00'; ctx.textAlign = 'right'; ctx.fillText(l.name, L + W - 4, Y(l.y) - 3);
    }
    let lx = L + 120;
    for (const s of series) {
      ctx.strokeStyle = s.color; ctx.lineWidth = 1.5; ctx.beginPath();
      s.pts.forEach((p, i) => (i ? ctx.lineTo(X(p[0]), Y(p[1])) : ctx.moveTo(X(p[0]), Y(p[1]))));
      ctx.stroke();
      if (series.length > 1) { ctx.fillStyle = s.color; ctx.textAlign = 'left'; ctx.fillText(s.name, lx, T - 5); lx += ctx.measureText(s.name).width + 14; }
    }
    ctx.lineWidth = 1;
    return 1;
  }

  function plots() {
    const M = D.motion, L = D.limits || {};
    let n = 0;
    n += plot($('speed'), [{ name: 'speed', color: '#1f77b4', pts: M.map(m => [m[0], m[1]]) }],
      { xlabel: 't (s)', ylabel: 'speed (m/s)', limits: L.max_vel_mps ? [{ name: 'max_vel ' + L.max_vel_mps, y: L.max_vel_mps }] : [] });
    n += plot($('acc'), [{ name: 'acceleration', color: '#2ca02c', pts: M.map(m => [m[0], m[2]]) }],
      { xlabel: 't (s)', ylabel: 'acceleration (m/s²), frame to frame from the flown velocity', ymax: L.max_acc_mps2 ? 3 * L.max_acc_mps2 : undefined,
        limits: L.max_acc_mps2 ? [{ name: 'max_acc ' + L.max_acc_mps2 + ' (axis cut at 3x)', y: L.max_acc_mps2 }] : [] });
    n += plot($('yawrate'), [{ name: 'yaw rate', color: '#9467bd', pts: M.map(m => [m[0], Math.abs(m[3])]) }],
      { xlabel: 't (s)', ylabel: '|yaw rate| (rad/s), frame to frame from the flown yaw (report.json: the commanded rate)',
        limits: L.yaw_rate_max_radps ? [{ name: 'max ' + L.yaw_rate_max_radps, y: L.yaw_rate_max_radps }] : [] });
    const names = ['total', 'global', 'esdf', 'trajectory', 'heading'].filter(k => D.stages.some(s => s[1][k] !== undefined));
    if (D.stages.length)
      n += plot($('stage-plot'), names.map((k, i) => ({ name: k, color: PALETTE[i], pts: D.stages.filter(s => s[1][k] !== undefined).map(s => [s[0], s[1][k]]) })),
        { xlabel: 't (s)', ylabel: 'planning time per plan (ms)' });
    const P = D.progress, vmax = Math.max(...P.map(p => p[1]), 1);
    n += plot($('progress'), [{ name: 'explored volume / ' + vmax.toFixed(0) + ' m³', color: '#c0392b', pts: P.map(p => [p[0], p[1] / vmax]) },
                              { name: 'coverage ratio', color: '#1f77b4', pts: P.map(p => [p[0], p[2]]) }],
      { xlabel: 't (s)', ylabel: 'fraction', ymax: 1.05 });
    return n;
  }

  metrics();
  floorPlan();
  const nPlots = plots();
  const st = $('report-status');
  st.dataset.map = D.plan.cells.length;
  st.dataset.plots = nPlots;
})();
