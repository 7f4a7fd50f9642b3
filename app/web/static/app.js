// sram serve: the operator page. Plain JavaScript, no build step; plots by uPlot (npm).
// State arrives over Server-Sent Events (/api/events): a full snapshot on (re)connect, then
// deltas with consecutive state_seq numbers; telemetry and video are latest-value-wins.
'use strict';

const S = {
  csrf: '', user: null, role: null, state: '-', allowed: [], job: null, locate: null,
  stateSeq: -1, es: null, alarms: [], history: [], lat: [], telemetryCount: 0, frames: [],
  corrected: [], tool: null, rho: [0, 0, 0, 0], recipeFields: [], partInfo: null,
};
window.sram = S;  // the browser test reads state from here

const $ = (id) => document.getElementById(id);
const fmt = (v, d = 4) => (v === null || v === undefined || Number.isNaN(v)) ? '-' : Number(v).toFixed(d);
const esc = (s) => String(s).replace(/[&<>"']/g, (c) => ({'&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;'}[c]));
function uuid() {
  const b = new Uint8Array(16); crypto.getRandomValues(b);
  return Array.from(b, (x) => x.toString(16).padStart(2, '0')).join('');
}

async function api(method, path, body, isForm) {
  const opt = {method, headers: {}, credentials: 'same-origin'};
  if (method !== 'GET') opt.headers['X-CSRF-Token'] = S.csrf;
  if (body !== undefined) {
    if (isForm) opt.body = body;
    else { opt.headers['Content-Type'] = 'application/json'; opt.body = JSON.stringify(body); }
  }
  const r = await fetch(path, opt);
  let j = null;
  try { j = await r.json(); } catch (e) { j = {error: 'HTTP ' + r.status}; }
  if (r.status === 401) showLogin();
  if (!r.ok) { const err = new Error(j.error || ('HTTP ' + r.status)); err.status = r.status; err.body = j; throw err; }
  return j;
}

// ---------- session ----------
async function initSession() {
  const s = await api('GET', '/api/session');
  if (s.login_required && !s.user) { showLogin(); return false; }
  setSession(s);
  return true;
}
function setSession(s) {
  S.csrf = s.csrf; S.user = s.user; S.role = s.role;
  $('who').textContent = s.user + ' (' + s.role + ')';
  $('logout').classList.toggle('hidden', !s.login_required);
  document.querySelectorAll('.engineer').forEach((e) => e.classList.toggle('hidden', s.role === 'operator'));
  document.querySelectorAll('.admin').forEach((e) => e.classList.toggle('hidden', s.role !== 'admin' || !s.login_required));
}
function showLogin() { $('login').classList.remove('hidden'); }
$('login-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  try {
    const s = await api('POST', '/api/login', {user: $('login-user').value, password: $('login-password').value});
    s.login_required = true;
    setSession(s);
    $('login').classList.add('hidden');
    $('login-error').textContent = '';
    start();
  } catch (e) { $('login-error').textContent = e.message; }
});
$('logout').addEventListener('click', async () => { await api('POST', '/api/logout', {}); location.reload(); });

// ---------- tabs ----------
document.querySelectorAll('#tabs button').forEach((b) => b.addEventListener('click', () => showView(b.dataset.view)));
function showView(v) {
  document.querySelectorAll('#tabs button').forEach((b) => b.classList.toggle('active', b.dataset.view === v));
  document.querySelectorAll('.view').forEach((s) => s.classList.toggle('hidden', s.id !== 'view-' + v));
  if (v === 'run') { resizePlots(); drawTop(); }
  if (v === 'users') loadUsers();
}

// ---------- users (admins) ----------
async function loadUsers() {
  try { renderUsers(await api('GET', '/api/users')); } catch (e) { $('users-msg').textContent = e.message; }
}
function renderUsers(list) {
  const roles = ['operator', 'engineer', 'admin'];
  $('users-table').querySelector('tbody').innerHTML = list.map((u) => '<tr class="user-row" data-name="' + esc(u.name) + '"><td>' +
    esc(u.name) + '</td><td>' + esc(u.role) + '</td><td><select class="u-role">' +
    roles.map((r) => '<option' + (r === u.role ? ' selected' : '') + '>' + r + '</option>').join('') +
    '</select> <button class="u-setrole">set</button></td><td><input class="u-pw" type="password" autocomplete="new-password"> ' +
    '<button class="u-reset">reset</button></td><td><button class="u-remove">remove</button></td></tr>').join('');
  $('users-table').querySelectorAll('tr.user-row').forEach((tr) => {
    const name = tr.dataset.name;
    const act = async (path, body, what) => {
      try { await api('POST', path, Object.assign({name}, body)); $('users-msg').textContent = what + ': ' + name; loadUsers(); }
      catch (e) { $('users-msg').textContent = e.body && e.body.errors ? Object.values(e.body.errors).join('; ') : e.message; }
    };
    tr.querySelector('.u-setrole').onclick = () => act('/api/users/role', {role: tr.querySelector('.u-role').value}, 'role set');
    tr.querySelector('.u-reset').onclick = () => act('/api/users/password', {password: tr.querySelector('.u-pw').value}, 'password reset');
    tr.querySelector('.u-remove').onclick = () => { if (confirm('remove ' + name + '?')) act('/api/users/remove', {}, 'removed'); };
  });
}
$('user-add').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  try {
    await api('POST', '/api/users', {name: $('user-name').value, role: $('user-role').value, password: $('user-password').value});
    $('users-msg').textContent = 'added ' + $('user-name').value;
    $('user-password').value = '';
    loadUsers();
  } catch (e) { $('users-msg').textContent = e.body && e.body.errors ? Object.values(e.body.errors).join('; ') : e.message; }
});

// ---------- events ----------
function connect() {
  if (S.es) S.es.close();
  const es = new EventSource('/api/events');
  S.es = es;
  es.addEventListener('snapshot', (m) => {
    const d = JSON.parse(m.data);
    S.stateSeq = d.state_seq;
    applyStatus(d.status);
    S.alarms = d.alarms; renderAlarms();
    S.history = d.history; renderHistory();
    $('link').textContent = 'live'; $('link').classList.remove('down');
  });
  const delta = (handler) => (m) => {
    const d = JSON.parse(m.data);
    if (d.state_seq !== S.stateSeq + 1) { connect(); return; }  // a gap: start over from a snapshot
    S.stateSeq = d.state_seq;
    handler(d);
  };
  es.addEventListener('state', delta((d) => setState(d.state, d.allowed)));
  es.addEventListener('job', delta((d) => setJob(d.job)));
  es.addEventListener('locate', delta((d) => setLocate(d.locate)));
  es.addEventListener('alarm', delta((d) => {
    const i = S.alarms.findIndex((a) => a.id === d.alarm.id);
    if (i >= 0) S.alarms[i] = d.alarm; else S.alarms.unshift(d.alarm);
    renderAlarms();
  }));
  es.addEventListener('job_done', delta((d) => renderSummary(d.summary)));
  es.addEventListener('history', delta((d) => { S.history.unshift(d.row); renderHistory(); }));
  es.addEventListener('heartbeat', (m) => { S.lastBeat = Date.now(); });
  es.addEventListener('telemetry', (m) => onTelemetry(JSON.parse(m.data)));
  es.addEventListener('video', (m) => onVideo(JSON.parse(m.data)));
  es.onerror = () => { $('link').textContent = 'reconnecting'; $('link').classList.add('down'); };
}
setInterval(() => {  // no heartbeat for 3 s: the link is down (EventSource retries by itself)
  if (S.lastBeat && Date.now() - S.lastBeat > 3000) { $('link').textContent = 'no heartbeat'; $('link').classList.add('down'); }
}, 1000);

function applyStatus(st) {
  setState(st.state, st.allowed);
  if (st.job) setJob(st.job);
  setLocate(st.locate);
  if (st.summary) renderSummary(st.summary);
  $('cam-scene').value = st.scene || 'part';
}

const ABNORMAL = ['Aborting', 'Aborted', 'Holding', 'Held', 'Stopping'];
function setState(state, allowed) {
  S.state = state; S.allowed = allowed || [];
  for (const id of ['state', 'run-state']) {
    $(id).textContent = state;
    $(id).classList.toggle('state-abnormal', ABNORMAL.includes(state));
  }
  renderCommands();
  if (state === 'Starting') { S.corrected = []; resetPlots(); }
}

// ---------- job view ----------
async function loadParts() {
  const list = await api('GET', '/api/parts');
  const sel = $('part-select');
  const keep = sel.value;
  sel.innerHTML = list.map((p) => '<option>' + esc(p) + '</option>').join('');
  if (list.includes(keep)) sel.value = keep;
  else if (list.includes('parts/paper_part.dxf')) sel.value = 'parts/paper_part.dxf';
  await partInfo();
}
async function partInfo() {
  $('part-error').textContent = '';
  try {
    const info = await api('GET', '/api/parts/info?file=' + encodeURIComponent($('part-select').value));
    S.partInfo = info;
    $('part-index').innerHTML = info.parts.map((p) => '<option value="' + p.index + '">' + p.index + '</option>').join('');
    showPart(0);
  } catch (e) { $('part-error').textContent = e.message; S.partInfo = null; }
}
function showPart(i) {
  const p = S.partInfo.parts[i];
  const rows = [['parts in drawing', S.partInfo.parts.length], ['primitives', p.primitives], ['holes', p.holes],
    ['bbox mm', fmt(p.bbox_min_mm[0], 1) + ', ' + fmt(p.bbox_min_mm[1], 1) + ' .. ' + fmt(p.bbox_max_mm[0], 1) + ', ' + fmt(p.bbox_max_mm[1], 1)],
    ['perimeter mm', fmt(p.perimeter_mm, 2)], ['area mm2', fmt(p.area_mm2, 1)], ['net area mm2', fmt(p.net_area_mm2, 1)],
    ['closed', p.closed ? 'yes' : 'NO'], ['warnings', (S.partInfo.warnings || []).join('; ') || 'none']];
  $('part-info').innerHTML = rows.map((r) => '<tr><td>' + r[0] + '</td><td>' + esc(r[1]) + '</td></tr>').join('');
  drawOutline($('part-canvas'), [{loops: p.outline, color: '#202020', width: 1.5}]);
}
$('part-select').addEventListener('change', partInfo);
$('part-index').addEventListener('change', () => showPart(Number($('part-index').value)));
$('upload-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  const f = $('upload-file').files[0];
  if (!f) return;
  const fd = new FormData(); fd.append('file', f, f.name);
  try {
    const r = await api('POST', '/api/parts/upload', fd, true);
    await loadParts(); $('part-select').value = r.file; await partInfo();
  } catch (e) { $('part-error').textContent = e.message; }
});

async function loadRecipeForm() {
  S.recipeFields = await api('GET', '/api/recipe/fields');
  $('recipe-form').innerHTML = S.recipeFields.map((f) =>
    '<div class="recipe-field"><label for="rf-' + f.key + '">' + esc(f.label) + ' <span class="dim">' + esc(f.key) + '</span></label>' +
    '<input id="rf-' + f.key + '" data-key="' + f.key + '" value="' + f.value + '"><span class="dim">' + esc(f.unit) + '</span>' +
    '<span class="field-error" id="re-' + f.key + '"></span></div>').join('');
  const saved = await api('GET', '/api/recipes');
  S.recipes = saved;
  $('recipe-saved').innerHTML = '<option value="">(defaults)</option>' + saved.map((r) => '<option>' + esc(r.name) + '</option>').join('');
}
function recipeValues() {
  const r = {};
  document.querySelectorAll('#recipe-form input').forEach((i) => { r[i.dataset.key] = i.value; });
  return r;
}
function showFieldErrors(errors) {
  document.querySelectorAll('#recipe-form .field-error').forEach((e) => { e.textContent = ''; });
  document.querySelectorAll('#recipe-form input').forEach((e) => e.classList.remove('bad'));
  let other = [];
  for (const [k, v] of Object.entries(errors || {})) {
    const el = $('re-' + k);
    if (el) { el.textContent = v; $('rf-' + k).classList.add('bad'); } else other.push(k + ': ' + v);
  }
  return other.join('; ');
}
$('recipe-saved').addEventListener('change', () => {
  const r = (S.recipes || []).find((x) => x.name === $('recipe-saved').value);
  const values = r ? r.recipe : Object.fromEntries(S.recipeFields.map((f) => [f.key, f.value]));
  for (const [k, v] of Object.entries(values)) if ($('rf-' + k)) $('rf-' + k).value = v;
  showFieldErrors({});
});
$('recipe-validate').addEventListener('click', async () => {
  try { await api('POST', '/api/recipe/validate', {recipe: recipeValues()}); showFieldErrors({}); $('recipe-msg').textContent = 'recipe valid'; }
  catch (e) { $('recipe-msg').textContent = showFieldErrors(e.body && e.body.errors) || 'recipe has errors'; }
});
$('recipe-save').addEventListener('click', async () => {
  try {
    await api('POST', '/api/recipes', {name: $('recipe-name').value, recipe: recipeValues()});
    showFieldErrors({}); $('recipe-msg').textContent = 'saved'; await loadRecipeForm();
  } catch (e) { $('recipe-msg').textContent = showFieldErrors(e.body && e.body.errors) || e.message; }
});
$('job-load').addEventListener('click', async () => {
  $('job-msg').textContent = 'loading';
  const body = {part: $('part-select').value, part_index: Number($('part-index').value || -1)};
  if ($('recipe-saved').value) body.recipe_name = $('recipe-saved').value; else body.recipe = recipeValues();
  try {
    const j = await api('POST', '/api/job/load', body);
    showFieldErrors({});
    $('job-msg').textContent = 'job loaded: ' + j.part_file + ' - next: Camera, locate and accept the seed';
  } catch (e) { $('job-msg').textContent = showFieldErrors(e.body && e.body.errors) || e.message; }
});
function setJob(job) { S.job = job; drawTop(); }

// ---------- camera view ----------
function onVideo(v) {
  $('cam-img').src = 'data:image/jpeg;base64,' + v.jpeg;
  S.frameSize = [v.width, v.height];
  $('cam-svg').setAttribute('viewBox', '0 0 ' + v.width + ' ' + v.height);
  const now = Date.now();
  S.frames.push(now);
  S.frameCount = (S.frameCount || 0) + 1;
  while (S.frames.length && now - S.frames[0] > 2000) S.frames.shift();
  $('cam-fps').textContent = (S.frames.length / 2).toFixed(1) + ' frames/s, ' + v.width + 'x' + v.height;
}
const STATUS_TEXT = {found: 'part found', ambiguous: 'AMBIGUOUS: pick a candidate', not_found: 'PART NOT FOUND',
  two_parts: 'TWO PARTS IN VIEW', upside_down: 'PART UPSIDE DOWN', cut_by_border: 'PART CUT BY THE IMAGE BORDER', error: 'LOCATE FAILED'};
function setLocate(l) {
  S.locate = l;
  const svg = $('cam-svg');
  svg.innerHTML = '';
  if (!l) { $('cam-status').textContent = '-'; $('cam-result').innerHTML = ''; $('cam-candidates').innerHTML = ''; $('cam-warnings').innerHTML = ''; return; }
  $('cam-status').textContent = STATUS_TEXT[l.status] || l.status;
  $('cam-status').classList.toggle('abnormal', l.status !== 'found');
  const poly = (pts, stroke, w, dash) => {
    const e = document.createElementNS('http://www.w3.org/2000/svg', 'polyline');
    e.setAttribute('points', pts.map((p) => p[0] + ',' + p[1]).join(' '));
    e.setAttribute('fill', 'none'); e.setAttribute('stroke', stroke); e.setAttribute('stroke-width', w);
    if (dash) e.setAttribute('stroke-dasharray', dash);
    svg.appendChild(e);
  };
  if (l.overlay) {
    if (l.status === 'ambiguous') (l.candidates || []).forEach((c) => c.overlay.forEach((loop) => poly(loop, '#ffffff', 0.8, '4 3')));
    l.overlay.outline.forEach((loop) => poly(loop, l.status === 'found' ? '#00e0ff' : '#ff9000', 1.6));
    poly(l.overlay.ellipse, '#ffff00', 1.2);
    poly([l.overlay.origin, l.overlay.x_axis], '#ffff00', 1.5);
    $('cam-img').title = 'covariance ellipse magnified x' + fmt(l.overlay.ellipse_scale, 0);
  }
  const rows = [];
  if (l.pose) {
    rows.push(['pose x, y mm / theta deg', fmt(l.pose[0], 3) + ', ' + fmt(l.pose[1], 3) + ' / ' + fmt(l.pose[2], 3)]);
    rows.push(['sigma x, y mm / theta deg', fmt(l.sigma[0], 4) + ', ' + fmt(l.sigma[1], 4) + ' / ' + fmt(l.sigma[2], 4)]);
    rows.push(['covariance ellipse', '1-sigma, drawn x' + fmt(l.overlay.ellipse_scale, 0)]);
    rows.push(['score', fmt(l.score, 3)]);
    rows.push(['edge points', l.diagnostics.edge_points]);
  }
  if (l.error) rows.push(['error', esc(l.error)]);
  $('cam-result').innerHTML = rows.map((r) => '<tr><td>' + r[0] + '</td><td>' + r[1] + '</td></tr>').join('');
  $('cam-candidates').innerHTML = l.status === 'ambiguous' ? l.candidates.map((c, i) =>
    '<label class="candidate"><input type="radio" name="cand" value="' + i + '"> candidate ' + i + ': ' +
    fmt(c.pose[0], 2) + ', ' + fmt(c.pose[1], 2) + ' / ' + fmt(c.pose[2], 2) + ' deg, score ' + fmt(c.score, 3) + '</label>').join('') : '';
  $('cam-warnings').innerHTML = (l.warnings || []).map((w) => '<li>' + esc(w) + '</li>').join('');
  $('cam-accept').disabled = !(l.status === 'found' || l.status === 'ambiguous');
}
$('cam-locate').addEventListener('click', async () => {
  $('cam-msg').textContent = 'locating';
  try { await api('POST', '/api/camera/locate', {}); $('cam-msg').textContent = ''; } catch (e) { $('cam-msg').textContent = e.message; }
});
$('cam-accept').addEventListener('click', async () => {
  const c = document.querySelector('input[name=cand]:checked');
  try {
    const s = await api('POST', '/api/camera/accept', {candidate: c ? Number(c.value) : -1});
    $('cam-msg').textContent = 'seed accepted: rho0 ' + s.rho0.map((v) => fmt(v, 3)).join(', ') + ' - next: Run, start';
  } catch (e) { $('cam-msg').textContent = e.message; }
});
$('cam-scene').addEventListener('change', async () => {
  try { await api('POST', '/api/camera/scene', {scene: $('cam-scene').value}); } catch (e) { $('cam-msg').textContent = e.message; }
});

// ---------- run view ----------
const COMMANDS = ['reset', 'start', 'hold', 'unhold', 'stop', 'abort', 'clear'];
function renderCommands() {
  const box = $('commands');
  if (!box.children.length)
    box.innerHTML = COMMANDS.map((c) => '<button id="cmd-' + c + '" data-cmd="' + c + '">' + c + '</button>').join('');
  COMMANDS.forEach((c) => { $('cmd-' + c).disabled = !S.allowed.includes(c); });
}
$('commands').addEventListener('click', async (ev) => {
  const c = ev.target.dataset && ev.target.dataset.cmd;
  if (!c) return;
  const id = uuid();  // one id per press: a retried request is harmless
  try { const r = await api('POST', '/api/command', {name: c, id}); $('cmd-msg').textContent = c + ' (' + id.slice(0, 8) + '): ' + r.state; }
  catch (e) { $('cmd-msg').textContent = c + ': ' + e.message; }
});

const WINDOW_S = 30;
const P = {};
function plotWidth(id) {
  const full = document.querySelector('.plots').clientWidth || 900;
  return Math.max(280, id.startsWith('plot-rho') ? Math.floor(full / 2) - 6 : full - 4);
}
function mkPlot(id, title, series, scales) {
  const el = $(id);
  const opts = {title, width: plotWidth(id), height: id.startsWith('plot-rho') ? 150 : 165, series: [{}].concat(series),
    scales: Object.assign({x: {time: false}}, scales || {}), legend: {live: false},
    axes: [{stroke: '#404040', grid: {stroke: '#c0c0c0'}}, {stroke: '#404040', grid: {stroke: '#c0c0c0'}}]};
  if (scales && scales.g) opts.axes.push({scale: 'g', side: 1, stroke: '#404040', grid: {show: false}});
  const data = [[]].concat(series.map(() => []));
  P[id] = {plot: new uPlot(opts, data, el), data};
}
function initPlots() {
  mkPlot('plot-force', 'normal force and f_d [N]', [{label: 'force', stroke: '#303030', width: 1}, {label: 'f_d', stroke: '#909090', dash: [6, 4], width: 1.5}]);
  mkPlot('plot-gain', 'sigma_a [mm] and gamma_a', [{label: 'sigma_a', stroke: '#303030', width: 1.5}, {label: 'gamma_a', stroke: '#808080', scale: 'g', width: 1.5}], {g: {range: [0, 1.05]}});
  mkPlot('plot-correction', 'path correction [mm]', [{label: 'correction', stroke: '#303030', width: 1.5}]);
  const names = ['dx [mm]', 'dy [mm]', 'theta [deg]', 'dr [mm]'];
  for (let k = 0; k < 4; k++)
    mkPlot('plot-rho' + k, 'estimate ' + names[k] + ' +- sigma', [{label: 'estimate', stroke: '#202020', width: 1.5},
      {label: '+sigma', stroke: '#a0a0a0', width: 1}, {label: '-sigma', stroke: '#a0a0a0', width: 1}]);
}
function resetPlots() { for (const p of Object.values(P)) { p.data.forEach((a) => { a.length = 0; }); p.plot.setData(p.data); } }
function resizePlots() {
  for (const [id, p] of Object.entries(P)) p.plot.setSize({width: plotWidth(id), height: id.startsWith('plot-rho') ? 150 : 165});
}
function push(id, t, values) {
  const d = P[id].data;
  d[0].push(t); values.forEach((v, i) => d[i + 1].push(v));
  while (d[0].length && d[0][0] < t - WINDOW_S) d.forEach((a) => a.shift());
}
let redrawPending = false;
function onTelemetry(t) {
  const lat = Date.now() - t.sample_wall_ms;
  S.lat.push(lat); if (S.lat.length > 5000) S.lat.shift();
  S.telemetryCount++;
  S.lastTelemetry = t;
  push('plot-force', t.t_s, [t.force_N, t.force_desired_N]);
  push('plot-gain', t.t_s, [t.sigma_a_mm, t.gamma_a]);
  push('plot-correction', t.t_s, [t.correction_mm]);
  for (let k = 0; k < 4; k++) push('plot-rho' + k, t.t_s, [t.rho[k], t.rho[k] + t.sigma[k], t.rho[k] - t.sigma[k]]);
  S.rho = t.rho; S.tool = t.tool;
  const last = S.corrected[S.corrected.length - 1];
  if (!last || Math.hypot(last[0] - t.command[0], last[1] - t.command[1]) > 0.3) S.corrected.push(t.command);
  $('progress-bar').style.width = (100 * t.progress).toFixed(1) + '%';
  $('progress-text').textContent = (100 * t.progress).toFixed(1) + ' % of the path, ' + t.time_left_s.toFixed(1) + ' s left, t = ' + t.t_s.toFixed(1) + ' s';
  if (!redrawPending) {
    redrawPending = true;
    requestAnimationFrame(() => {
      redrawPending = false;
      if ($('view-run').classList.contains('hidden')) return;
      for (const p of Object.values(P)) p.plot.setData(p.data);
      drawTop();
    });
  }
}
window.sramLatency = () => {  // p50 / p95 of sample -> browser latency (ms)
  const a = S.lat.slice().sort((x, y) => x - y);
  const q = (f) => a.length ? a[Math.min(a.length - 1, Math.floor(f * a.length))] : null;
  return {n: a.length, p50: q(0.5), p95: q(0.95), max: a.length ? a[a.length - 1] : null};
};

// rho moves the nominal part: rotate by theta about the part-frame origin, then shift by (dx, dy).
function moved(loops, rho) {
  const th = rho[2] * Math.PI / 180, c = Math.cos(th), s = Math.sin(th);
  return loops.map((l) => l.map((p) => [c * p[0] - s * p[1] + rho[0], s * p[0] + c * p[1] + rho[1]]));
}
function drawOutline(cv, layers, circles) {
  const ctx = cv.getContext('2d');
  ctx.clearRect(0, 0, cv.width, cv.height);
  let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
  layers.forEach((L) => L.loops.forEach((l) => l.forEach((p) => {
    lo = [Math.min(lo[0], p[0]), Math.min(lo[1], p[1])]; hi = [Math.max(hi[0], p[0]), Math.max(hi[1], p[1])];
  })));
  if (!isFinite(lo[0])) return;
  const m = 14, sc = Math.min((cv.width - 2 * m) / (hi[0] - lo[0] || 1), (cv.height - 2 * m) / (hi[1] - lo[1] || 1));
  const X = (p) => [m + (p[0] - lo[0]) * sc, cv.height - m - (p[1] - lo[1]) * sc];
  layers.forEach((L) => {
    ctx.strokeStyle = L.color; ctx.lineWidth = L.width; ctx.setLineDash(L.dash || []);
    L.loops.forEach((l) => {
      ctx.beginPath(); l.forEach((p, i) => { const q = X(p); if (i) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); });
      if (L.closed !== false) ctx.closePath();
      ctx.stroke();
    });
  });
  ctx.setLineDash([]);
  (circles || []).forEach((c) => {
    const q = X(c.at); ctx.strokeStyle = c.color; ctx.lineWidth = 1.5;
    ctx.beginPath(); ctx.arc(q[0], q[1], c.r * sc, 0, 2 * Math.PI); ctx.stroke();
  });
}
function drawTop() {
  const j = S.job;
  if (!j) return;
  const layers = [{loops: [j.nominal_path], color: '#b0b0b0', width: 1, closed: false, dash: [5, 4]}];
  if (j.truth_rho) layers.push({loops: moved(j.outline, j.truth_rho), color: '#202020', width: 2});
  layers.push({loops: moved(j.outline, S.rho), color: '#808080', width: 1.5, dash: [3, 2]});
  if (S.corrected.length > 1) layers.push({loops: [S.corrected], color: '#404040', width: 1.2, closed: false});
  const circles = S.tool ? [{at: S.tool, r: j.tool_radius_true_mm || j.tool_radius_mm, color: '#000000'}] : [];
  drawOutline($('topview'), layers, circles);
}
function renderSummary(s) {
  if (!s) { $('run-summary').innerHTML = ''; return; }
  const rows = [['outcome', s.outcome], ['duration s', fmt(s.duration_s, 1)]];
  if (s.rho_final) {
    rows.push(['rho final', s.rho_final.map((v) => fmt(v, 4)).join(', ')]);
    rows.push(['sigma', s.sigma_final.map((v) => fmt(v, 4)).join(', ')]);
    rows.push(['error', s.error_final.map((v) => fmt(v, 4)).join(', ')]);
    rows.push(['NEES', fmt(s.nees_final, 2)], ['converged', s.converged ? 'yes' : 'NO']);
    rows.push(['path error RMS mm', 'nominal ' + fmt(s.path_error_rms_mm.nominal, 3) + ', SRAM ' + fmt(s.path_error_rms_mm.sram, 3)]);
  }
  if (s.loop_compute_us) rows.push(['loop compute us p50 / p99', fmt(s.loop_compute_us.median, 1) + ' / ' + fmt(s.loop_compute_us.p99, 1)]);
  if (s.loop_jitter_us_p99 !== undefined) rows.push(['loop jitter us p99', fmt(s.loop_jitter_us_p99, 0)]);
  $('run-summary').innerHTML = rows.map((r) => '<tr><td>' + r[0] + '</td><td>' + esc(r[1]) + '</td></tr>').join('');
}

// ---------- alarms ----------
function renderAlarms() {
  const tb = $('alarm-table').querySelector('tbody');
  tb.innerHTML = S.alarms.map((a) => '<tr class="p' + a.priority + (a.active ? '' : ' inactive') + '"><td>' + a.priority + '</td><td>' +
    new Date(a.time_ns / 1e6).toLocaleTimeString() + '</td><td>' + esc(a.code) + '</td><td>' + esc(a.cause) + '</td><td>' +
    (a.active ? 'active' : 'cleared') + (a.acknowledged ? ', ack ' + esc(a.acknowledged_by) : ', unacknowledged') + '</td><td>' +
    (a.acknowledged ? '' : '<button data-ack="' + a.id + '">acknowledge</button>') + '</td></tr>').join('');
  const open = S.alarms.filter((a) => a.active || !a.acknowledged);
  const b = $('alarm-banner');
  b.classList.toggle('hidden', !open.length);
  if (open.length) {
    const top = Math.min(...open.map((a) => a.priority));
    b.className = 'alarm-banner p' + top;
    b.textContent = open.length + ' alarm(s): ' + open[0].code;
  }
}
$('alarm-table').addEventListener('click', async (ev) => {
  const id = ev.target.dataset && ev.target.dataset.ack;
  if (id) try { await api('POST', '/api/alarms/ack', {id: Number(id)}); } catch (e) { alert(e.message); }
});
$('fault-inject').addEventListener('click', async () => {
  try { await api('POST', '/api/sim/fault', {code: $('fault-code').value}); } catch (e) { alert(e.message); }
});

// ---------- history ----------
function renderHistory() {
  const tb = $('history-table').querySelector('tbody');
  tb.innerHTML = S.history.map((h) => {
    const links = h.dataset ? '<a href="/files/' + esc(h.dataset) + '/">dataset</a> <a href="/files/' + esc(h.evaluate) +
      '/fig_estimate.png">estimate</a> <a href="/files/' + esc(h.evaluate) + '/fig7.png">fig7</a> <a href="/files/' + esc(h.evaluate) + '/summary.json">evaluate</a>' : '';
    return '<tr class="history-row"><td>' + h.id + '</td><td>' + new Date(h.time_ns / 1e6).toLocaleString() + '</td><td>' + esc(h.operator) +
      '</td><td>' + esc(h.part) + '</td><td>' + esc(h.outcome) + '</td><td>' + (h.rho_final ? h.rho_final.map((v) => fmt(v, 4)).join(', ') : '-') +
      '</td><td>' + (h.sigma_final ? h.sigma_final.map((v) => fmt(v, 4)).join(', ') : '-') + '</td><td>' + (h.converged ? 'yes' : 'no') +
      '</td><td>' + fmt(h.nees, 2) + '</td><td>' + ((h.faults || []).map((f) => esc(f.code)).join(', ') || '-') + '</td><td>' +
      fmt(h.duration_s, 1) + '</td><td>' + links + '</td></tr>';
  }).join('');
}

// ---------- calibration ----------
$('calib-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  const fd = new FormData();
  for (const f of $('calib-images').files) fd.append('images', f, f.name);
  if ($('calib-table').files[0]) fd.append('table', $('calib-table').files[0], $('calib-table').files[0].name);
  const q = '?board=' + encodeURIComponent($('calib-board').value) + '&square=' + encodeURIComponent($('calib-square').value) +
    '&fix_aspect_ratio=' + ($('calib-fix').checked ? 1 : 0);
  $('calib-msg').textContent = 'calibrating';
  try {
    const r = await api('POST', '/api/calibration/camera' + q, fd, true);
    $('calib-msg').textContent = 'RMS ' + fmt(r.rms_px, 4) + ' px, fx ' + fmt(r.K[0][0], 3) + ' fy ' + fmt(r.K[1][1], 3) +
      ' cx ' + fmt(r.K[0][2], 3) + ' cy ' + fmt(r.K[1][2], 3) + (r.table_extrinsics ? ', table extrinsics RMS ' + fmt(r.table_extrinsics.rms_px, 4) + ' px' : '') +
      ' - written to ' + r.camera_file;
    $('calib-result').innerHTML = '<tr><th>view</th><th>error px</th></tr>' + r.views.map((v) => '<tr><td>' + esc(v.name) + '</td><td>' + fmt(v.error_px, 4) + '</td></tr>').join('');
  } catch (e) { $('calib-msg').textContent = e.body && e.body.errors ? Object.entries(e.body.errors).map((x) => x.join(': ')).join('; ') : e.message; }
});
$('tare').addEventListener('click', async () => {
  try { const r = await api('POST', '/api/calibration/tare', {}); const f = (v) => v.map((x) => x.toFixed(3)).join(', ');
    $('tare-msg').textContent = 'bias removed: ' + f(r.bias_N) + ' N, left: ' + f(r.residual_N) + ' N (noise ' + f(r.sigma_N) + ' N, ' + r.samples + ' samples, ' + r.device + ')'; }
  catch (e) { $('tare-msg').textContent = e.message; }
});
$('stiff-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  const f = $('stiff-file').files[0];
  if (!f) return;
  const fd = new FormData(); fd.append('log', f, f.name);
  try {
    const r = await api('POST', '/api/calibration/stiffness', fd, true);
    $('stiff-result').innerHTML = Object.entries(r).map((x) => '<tr><td>' + esc(x[0]) + '</td><td>' + fmt(x[1], 4) + '</td></tr>').join('');
    $('stiff-msg').textContent = '';
  } catch (e) { $('stiff-msg').textContent = e.message; }
});

// ---------- start ----------
let started = false;
async function start() {
  if (started) return;
  started = true;
  initPlots();
  connect();
  await Promise.all([loadParts(), loadRecipeForm()]);
}
initSession().then((ok) => { if (ok) start(); });
