// The bench page's drawing: Table I, explored volume over time, flown paths, stage timings, from
// D (scenes, args) and TABLE (table.md) that faep bench writes into bench.html.
const COLORS = ['#c0392b', '#2980b9', '#27ae60', '#8e44ad', '#d35400', '#16a085', '#7f8c8d', '#2c3e50', '#f39c12'];
document.getElementById('args').innerHTML = Object.entries(D.args).map(([k, v]) =>
  `<b>${k}</b> ${Array.isArray(v) ? v.join(', ') : v}`).join(' &nbsp; ');
// Table I from table.md: its pipe rows become table rows (the first is the header, the |---| row is skipped).
const rows = TABLE.split('\n').filter(l => l.trim().startsWith('|') && !/^\|[\s\-:|]+\|$/.test(l.trim()));
document.getElementById('table').innerHTML = rows.map((l, i) => '<tr>' + l.trim().slice(1, -1).split('|')
  .map(c => i === 0 ? `<th>${c.trim()}</th>` : `<td>${c.trim()}</td>`).join('') + '</tr>').join('');
const root = document.getElementById('scenes');
for (const [scene, S] of Object.entries(D.scenes)) {
  const sec = document.createElement('div');
  sec.innerHTML = `<h2>${scene}</h2><h3>Explored volume over time (every run; cf. the paper's Fig. 6)</h3>
    <div class="legend"></div><div class="runs"></div><canvas class="vol" width="900" height="320"></canvas>
    <h3>Flown paths (first seed of each method; cf. Fig. 5)</h3><div class="row paths"></div>
    <h3>Stage timings per method (ms: mean / p95 / max over all runs)</h3><table class="stages"></table>`;
  root.appendChild(sec);
  const M = S.methods;
  sec.querySelector('.legend').innerHTML = M.map((m, i) =>
    `<span style="color:${COLORS[i % COLORS.length]}">&#9632; ${m.method} (avg ${m.time.toFixed(1)} s, ${m.dist.toFixed(1)} m, ${m.vol.toFixed(1)} m³)</span>`).join('');
  sec.querySelector('.runs').innerHTML = 'Run reports: ' + M.map(m => m.method + ' ' +
    m.curves.map(cv => `<a href="${cv.href}">seed ${cv.seed}</a>`).join(' ')).join(' · ');
  // Volume curves.
  const c = sec.querySelector('.vol'), ctx = c.getContext('2d');
  let tmax = 1, vmax = 1;
  M.forEach(m => m.curves.forEach(cv => cv.points.forEach(p => { tmax = Math.max(tmax, p[0]); vmax = Math.max(vmax, p[1]); })));
  const W = c.width - 70, H = c.height - 45;
  ctx.strokeStyle = '#888'; ctx.strokeRect(60, 10, W, H); ctx.fillStyle = '#222'; ctx.font = '12px sans-serif';
  for (let k = 0; k <= 4; ++k) {
    ctx.fillText((vmax * k / 4).toFixed(0), 8, 14 + H - H * k / 4);
    ctx.fillText((tmax * k / 4).toFixed(0) + ' s', 50 + W * k / 4, H + 28);
  }
  ctx.fillText('m³', 30, 24);
  M.forEach((m, i) => {
    ctx.strokeStyle = COLORS[i % COLORS.length]; ctx.lineWidth = 1.6;
    m.curves.forEach(cv => {
      ctx.beginPath();
      cv.points.forEach((p, j) => { const x = 60 + W * p[0] / tmax, y = 10 + H - H * p[1] / vmax; j ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
      ctx.stroke();
    });
  });
  // Paths on the final map of that run.
  const paths = sec.querySelector('.paths');
  M.forEach((m, i) => {
    const g = m.grid, box = document.createElement('div');
    box.innerHTML = `<div>${m.method} (seed ${m.seed})</div>`;
    const cv = document.createElement('canvas');
    const scale = Math.max(1, Math.floor(420 / Math.max(g.nx, 1)));
    cv.width = g.nx * scale; cv.height = g.ny * scale; box.appendChild(cv); paths.appendChild(box);
    const x = cv.getContext('2d'), img = x.createImageData(g.nx, g.ny);
    const col = {'0': [235, 235, 235], '1': [255, 255, 255], '2': [60, 60, 60]};
    for (let k = 0; k < g.cells.length; ++k) { const q = col[g.cells[k]]; img.data.set([q[0], q[1], q[2], 255], 4 * k); }
    const off = document.createElement('canvas'); off.width = g.nx; off.height = g.ny; off.getContext('2d').putImageData(img, 0, 0);
    x.imageSmoothingEnabled = false; x.drawImage(off, 0, 0, cv.width, cv.height);
    const x0 = m.box.min[0], y1 = m.box.max[1], s = scale / g.res;
    x.strokeStyle = COLORS[i % COLORS.length]; x.lineWidth = 2; x.beginPath();
    m.path.forEach((p, j) => { const px = (p[0] - x0) * s, py = (y1 - p[1]) * s; j ? x.lineTo(px, py) : x.moveTo(px, py); });
    x.stroke();
  });
  // Stage timings.
  const stages = [...new Set(M.flatMap(m => Object.keys(m.stages)))].sort();
  sec.querySelector('.stages').innerHTML = '<tr><th>stage</th>' + M.map(m => `<th>${m.method}</th>`).join('') + '</tr>' +
    stages.map(st => `<tr><td>${st}</td>` + M.map(m => { const v = m.stages[st];
      return `<td>${v ? v.mean.toFixed(2) + ' / ' + v.p95.toFixed(2) + ' / ' + v.max.toFixed(2) : '-'}</td>`; }).join('') + '</tr>').join('');
}
