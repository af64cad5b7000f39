// The session list of `faep serve --http`: polls /sessions.json every second and links each live
// session to its viewer page (view?session=ID), passing the page's token on.
(function () {
  'use strict';
  const token = new URLSearchParams(location.search).get('token');
  const withToken = p => { if (token) p.set('token', token); return p; };
  const table = document.getElementById('sessions'), body = table.querySelector('tbody');
  const status = document.querySelector('.status');

  function show(list) {
    body.textContent = '';
    for (const s of list) {
      const tr = document.createElement('tr'), a = document.createElement('a');
      a.href = 'view?' + withToken(new URLSearchParams({ session: s.id })).toString();
      a.textContent = s.id; a.className = 'session';
      const cells = [a, document.createTextNode(s.label || ''), document.createTextNode(String(s.pages))];
      for (const c of cells) { const td = document.createElement('td'); td.appendChild(c); tr.appendChild(td); }
      body.appendChild(tr);
    }
    table.dataset.count = list.length;
    status.textContent = list.length ? list.length + ' live session(s); open one to watch it' : 'no live session yet (this list refreshes every second)';
  }
  function poll() {
    fetch('sessions.json?' + withToken(new URLSearchParams()).toString(), { cache: 'no-store' })
      .then(r => { if (!r.ok) throw new Error('sessions.json: HTTP ' + r.status); return r.json(); })
      .then(show)
      .catch(e => { status.textContent = String(e.message || e); })
      .finally(() => setTimeout(poll, 1000));
  }
  poll();
})();
