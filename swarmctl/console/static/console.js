(function () {
  // The token comes once in the address (?token=); it is kept in memory only and sent as a
  // header, never as a cookie, and the address bar forgets it.
  // a finished run (swarmctl report's console.html): its data is in the page, nothing to steer
  const embedded = document.getElementById('console-data');
  const REPLAY = embedded ? JSON.parse(embedded.textContent) : null;
  const params = new URLSearchParams(location.search);
  const TOKEN = params.get('token') || '';
  if (!REPLAY) history.replaceState(null, '', location.pathname);
  const $ = id => document.getElementById(id);
  let M = null, D = null, ended = null;

  async function call(method, path, body) {
    if (REPLAY) {
      const got = {'/api/status': REPLAY.status, '/api/uavs': REPLAY.uavs, '/api/map': REPLAY.map}[path];
      if (method !== 'GET' || got === undefined) throw new Error('read-only: a finished run');
      return got;
    }
    const init = {method, headers: {'Authorization': 'Bearer ' + TOKEN}, cache: 'no-store'};
    if (body !== undefined) {
      init.headers['Content-Type'] = 'application/json';
      init.body = JSON.stringify(body);
    }
    const r = await fetch(path, init);
    const data = await r.json().catch(() => ({}));
    if (!r.ok) {
      const d = data.detail;
      throw new Error(r.status + ': ' + (typeof d === 'string' ? d : JSON.stringify(d)));
    }
    return data;
  }
  function post(path, body) {
    $('error').textContent = '';
    return call('POST', path, body === undefined ? {} : body).then(refresh)
      .catch(e => { $('error').textContent = String(e.message || e); });
  }
  const td = (tr, text) => { const c = document.createElement('td'); c.textContent = text; tr.appendChild(c); return c; };

  function drawUavs(uavs, status) {
    const layer = M.uavLayer;
    while (layer.firstChild) layer.removeChild(layer.firstChild);
    uavs.forEach(u => {
      if (!u.position_m) return;
      const m = u.uav === status.master, x = M.X(u.position_m[0]), y = M.Y(u.position_m[1]);
      M.el('circle', {cx: x, cy: y, r: m ? 7 : 5, fill: m ? '#e41a1c' : '#fff', stroke: '#000',
                      'data-uav': u.uav}, layer);
      M.el('text', {x: x + 8, y: y - 6, 'font-size': 11, fill: '#000'}, layer).textContent =
        u.uav + ' ' + u.role + (u.battery_percent === null ? '' : ' ' + Math.round(u.battery_percent) + '%');
    });
    const body = $('uavs').tBodies[0];
    body.replaceChildren(...uavs.map(u => {
      const tr = document.createElement('tr');
      tr.dataset.uav = u.uav;
      [u.uav, u.role, u.state, u.layer + ' (' + u.layer_alt_m + ' m)',
       u.battery_percent === null ? '-' : Math.round(u.battery_percent) + '%', u.link,
       u.target_node === null ? '-' : u.target_node].forEach(v => td(tr, v));
      const c = td(tr, '');
      ['busy', 'free', 'release', 'add'].forEach(k => {
        const b = document.createElement('button');
        b.textContent = k; b.dataset.uav = u.uav; b.dataset.call = k;
        b.addEventListener('click', () => post('/api/uavs/' + encodeURIComponent(u.uav) + '/' + k));
        c.appendChild(b);
      });
      return tr;
    }));
  }

  function drawStatus(s) {
    ended = s.ended;
    $('mission').textContent = '· ' + s.mission;
    $('status').textContent = 't = ' + s.t_s.toFixed(1) + ' s · round ' + s.round + ' · master ' + (s.master || '-') +
      (s.paused ? ' · PAUSED' : '') + (s.ended ? ' · ended: ' + s.ended : '');
    const p = s.plan;
    $('plan').textContent = p ? 'round ' + p.round + ': master ' + (p.master || '-') + ' · chain ' +
      p.chain.join(' \u2192 ') + ' · ' + Object.entries(p.assignment).map(([u, n]) => u + '\u2192' + n).join(', ') : '-';
    if (p) M.drawChain(p.chain);
    const body = $('tickets').tBodies[0];
    body.replaceChildren(...s.tickets.slice().reverse().slice(0, 30).map(t => {
      const tr = document.createElement('tr');
      tr.className = t.state; tr.dataset.ticket = t.id; tr.dataset.state = t.state;
      td(tr, t.id);
      td(tr, t.call + (t.uav ? ' ' + t.uav : '') + (t.node !== null ? ' node ' + t.node : ''));
      td(tr, t.queued_t_s.toFixed(1) + ' s');
      td(tr, t.state === 'applied' ? 'applied at ' + t.applied_t_s.toFixed(1) + ' s' : 'queued');
      return tr;
    }));
  }

  async function refresh() {
    try {
      const [s, u, m] = await Promise.all([call('GET', '/api/status'), call('GET', '/api/uavs'),
                                           call('GET', '/api/map')]);
      M.paint(m.visits);
      drawStatus(s);
      drawUavs(u, s);
      document.body.dataset.ready = '1';
    } catch (e) {
      $('status').textContent = 'no answer from swarmctl (' + (e.message || e) + ')';
    }
  }

  function addEvent(e) {
    const li = document.createElement('li');
    const rest = Object.entries(e).filter(([k]) => k !== 'type' && k !== 't_s')
      .map(([k, v]) => k + '=' + JSON.stringify(v)).join(' ');
    li.textContent = 't=' + Number(e.t_s || 0).toFixed(1) + ' ' + e.type + ' ' + rest;
    const list = $('events');
    list.insertBefore(li, list.firstChild);
    while (list.children.length > 500) list.removeChild(list.lastChild);
  }

  function stream() {
    if (REPLAY) { REPLAY.events.forEach(addEvent); return; }
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const ws = new WebSocket(proto + '//' + location.host + '/api/events?token=' + encodeURIComponent(TOKEN));
    ws.onmessage = m => addEvent(JSON.parse(m.data));
    ws.onclose = () => { if (!ended) setTimeout(stream, 2000); };
  }

  async function start() {
    D = await call('GET', '/api/map');
    M = swarmMap($('map'), D, 520);
    if (REPLAY) {
      document.body.classList.add('readonly');
      $('readonly-note').textContent = 'A finished run, read-only: the final visits, the last round and where each ' +
        'UAV was last. ';
      await refresh();
      stream();
      return;
    }
    M.svg.addEventListener('click', ev => {
      const node = ev.target.getAttribute && ev.target.getAttribute('data-node');
      if (node !== null && node !== undefined) { post('/api/target', {node: Number(node)}); return; }
      const pt = M.svg.createSVGPoint(); pt.x = ev.clientX; pt.y = ev.clientY;
      const q = pt.matrixTransform(M.svg.getScreenCTM().inverse());
      post('/api/target', {x_m: Math.round(M.unX(q.x) * 100) / 100, y_m: Math.round(M.unY(q.y) * 100) / 100});
    });
    $('pause').addEventListener('click', () => post('/api/pause'));
    $('resume').addEventListener('click', () => post('/api/resume'));
    $('abort').addEventListener('click', () => post('/api/abort'));
    await refresh();
    setInterval(refresh, 1000);
    stream();
  }
  start().catch(e => { $('status').textContent = 'cannot start: ' + (e.message || e); });
})();
