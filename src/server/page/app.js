// buyofu's page: search, watch (Canvas 2D stick figures), download. Plain
// JavaScript against the same-origin HTTP API; nothing is loaded from elsewhere.
'use strict';

const BACKGROUND = [243, 241, 234]; // the canvas fill, #f3f1ea (the self-check compares with it)
const TOP = 12; // cards per search
const PAGE_FPS = 30; // frames are asked for at most this rate (smaller payloads)

const $ = (id) => document.getElementById(id);
const el = (tag, attrs = {}, ...kids) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v; else if (k === 'text') e.textContent = v; else e.setAttribute(k, v);
  }
  for (const k of kids) if (k) e.append(k);
  return e;
};

class ApiError extends Error {
  constructor(status, message) { super(message); this.status = status; }
}

async function api(path) {
  const r = await fetch(path, { headers: { Accept: 'application/json' } });
  let body = null;
  try { body = await r.json(); } catch (_) { body = null; }
  if (!r.ok) throw new ApiError(r.status, (body && body.error) || `${r.status} ${r.statusText}`);
  return body;
}

function notice(text, isError) {
  const n = $('notice');
  n.hidden = !text;
  n.textContent = text || '';
  n.classList.toggle('error', !!isError);
}

// ---------- vocabulary suggestions ----------
const vocab = { part: null, words: [] };

async function loadVocabulary() {
  const part = $('part').value;
  if (vocab.part === part) return;
  try {
    const v = await api(`/api/vocabulary?part=${encodeURIComponent(part)}`);
    vocab.words = v.words.slice().sort((a, b) => b.count - a.count || a.word.localeCompare(b.word));
    for (const s of Object.keys(v.synonyms || {})) vocab.words.push({ word: s, count: 0, synonym: v.synonyms[s] });
    vocab.part = part;
  } catch (_) {
    vocab.words = []; // untrained: the status notice says what to run
  }
}

let suggestIndex = -1;
function showSuggestions() {
  const q = $('q').value;
  const m = /([^\s]*)$/.exec(q);
  const prefix = (m ? m[1] : '').toLowerCase();
  const box = $('suggest');
  box.innerHTML = '';
  suggestIndex = -1;
  if (!prefix) { box.hidden = true; return; }
  const hits = vocab.words.filter((w) => w.word.startsWith(prefix) && w.word !== prefix).slice(0, 8);
  for (const w of hits) {
    const li = el('li', { role: 'option' }, w.word, el('small', { text: w.synonym ? `= ${w.synonym}` : `${w.count}` }));
    li.addEventListener('mousedown', (ev) => { ev.preventDefault(); complete(w.word); });
    box.append(li);
  }
  box.hidden = hits.length === 0;
}

function complete(word) {
  const q = $('q');
  q.value = q.value.replace(/[^\s]*$/, word) + ' ';
  $('suggest').hidden = true;
  q.focus();
  scheduleSearch();
}

function moveSuggestion(delta) {
  const items = [...$('suggest').children];
  if (!items.length) return false;
  suggestIndex = (suggestIndex + delta + items.length) % items.length;
  items.forEach((li, i) => li.classList.toggle('active', i === suggestIndex));
  return true;
}

// ---------- the stick figure ----------
/** One card's figure: frames, camera (orbit by drag), playback. */
class Figure {
  constructor(canvas) {
    this.canvas = canvas;
    canvas.figure = this;
    this.ctx = canvas.getContext('2d');
    this.data = null;
    this.frame = 0;
    this.playing = false;
    this.pinned = false;
    this.yaw = 0.6;
    this.pitch = 0.25;
    this.listeners = [];
    this.attachOrbit();
  }

  setData(d) {
    this.data = d;
    this.frame = 0;
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (const f of d.frames) for (const p of f) for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
    if (!isFinite(lo[0])) { lo = [0, 0, 0]; hi = [1, 1, 1]; }
    this.centre = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    this.floor = lo[1];
    this.extent = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 0.5);
    this.draw();
  }

  get frames() { return this.data ? this.data.frames.length : 0; }

  setFrame(f) {
    if (!this.frames) return;
    this.frame = ((Math.floor(f) % this.frames) + this.frames) % this.frames;
    this.draw();
    for (const l of this.listeners) l(this.frame);
  }

  project(p) {
    const x = p[0] - this.centre[0], y = p[1] - this.centre[1], z = p[2] - this.centre[2];
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw), cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
    const x1 = x * cy - z * sy, z1 = x * sy + z * cy;
    const y2 = y * cp - z1 * sp, z2 = y * sp + z1 * cp;
    const w = this.canvas.width, h = this.canvas.height;
    const s = 0.82 * Math.min(w, h) / this.extent;
    return [w / 2 + x1 * s, h / 2 - y2 * s, z2];
  }

  draw() {
    const c = this.ctx, w = this.canvas.width, h = this.canvas.height;
    c.fillStyle = `rgb(${BACKGROUND.join(',')})`;
    c.fillRect(0, 0, w, h);
    if (!this.data || !this.frames) return;
    // floor grid under the figure, 0.5 m spacing
    c.strokeStyle = '#dcd8cc';
    c.lineWidth = 1;
    const g = Math.ceil(this.extent / 0.5) + 1;
    for (let i = -g; i <= g; i++) {
      for (const [a, b] of [[[i * 0.5, -g * 0.5], [i * 0.5, g * 0.5]], [[-g * 0.5, i * 0.5], [g * 0.5, i * 0.5]]]) {
        const p = this.project([this.centre[0] + a[0], this.floor, this.centre[2] + a[1]]);
        const q = this.project([this.centre[0] + b[0], this.floor, this.centre[2] + b[1]]);
        c.beginPath(); c.moveTo(p[0], p[1]); c.lineTo(q[0], q[1]); c.stroke();
      }
    }
    const pts = this.data.frames[this.frame].map((p) => this.project(p));
    const names = this.data.points;
    c.lineCap = 'round';
    c.lineWidth = Math.max(2, w / 110);
    for (const [a, b] of this.data.bones) {
      const n = names[b] || '';
      c.strokeStyle = /^(l_|left|.*_l$|.*left)/i.test(n) ? '#2563eb' : /^(r_|right|.*_r$|.*right)/i.test(n) ? '#c2410c' : '#1d2a3a';
      c.beginPath(); c.moveTo(pts[a][0], pts[a][1]); c.lineTo(pts[b][0], pts[b][1]); c.stroke();
    }
    c.fillStyle = '#1d2a3a';
    pts.forEach((p, i) => {
      const r = /head/i.test(names[i] || '') ? w / 40 : w / 110;
      c.beginPath(); c.arc(p[0], p[1], r, 0, 2 * Math.PI); c.fill();
    });
  }

  attachOrbit() {
    let drag = null;
    this.canvas.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY, yaw: this.yaw, pitch: this.pitch, moved: false };
      this.canvas.setPointerCapture(e.pointerId);
    });
    this.canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 4) drag.moved = true;
      this.yaw = drag.yaw + dx * 0.01;
      this.pitch = Math.max(-1.4, Math.min(1.4, drag.pitch + dy * 0.01));
      this.draw();
    });
    this.canvas.addEventListener('pointerup', () => {
      if (drag && !drag.moved) this.togglePin();
      drag = null;
    });
    this.canvas.addEventListener('mouseenter', () => { this.playing = true; kick(); });
    this.canvas.addEventListener('mouseleave', () => { this.playing = this.pinned; });
  }

  togglePin() {
    this.pinned = !this.pinned;
    this.playing = this.pinned;
    kick();
  }
}

// One animation loop for every playing figure.
const figures = new Set();
let last = null, running = false;
function kick() { if (!running) { running = true; last = null; requestAnimationFrame(tick); } }
function tick(t) {
  let any = false;
  for (const f of figures) {
    if (!f.playing || !f.frames || !document.body.contains(f.canvas)) continue;
    any = true;
    f.clock = (f.clock || 0) + (last === null ? 0 : (t - last) / 1000);
    const step = 1 / (f.data.fps || 30);
    if (f.clock >= step) {
      const n = Math.floor(f.clock / step);
      f.clock -= n * step;
      f.setFrame(f.frame + n);
    }
  }
  last = t;
  if (any) requestAnimationFrame(tick); else running = false;
}

// ---------- cards ----------
function fmt(x, d = 2) { return Number.isFinite(x) ? x.toFixed(d) : '-'; }

function explainBars(hit) {
  const box = el('div', { class: 'explain' });
  if (!hit || !hit.explain || !hit.explain.length) return box;
  const vals = hit.explain.map((e) => e.weight * (e.normalised !== undefined ? e.normalised : e.similarity));
  const total = vals.reduce((a, v) => a + Math.abs(v), 0) || 1;
  hit.explain.forEach((e, i) => {
    const share = vals[i] / total;
    const fill = el('div', { class: 'fill' + (share < 0 ? ' neg' : '') });
    fill.style.width = `${Math.round(Math.abs(share) * 100)}%`;
    box.append(el('div', { class: 'bar', title: `weight ${fmt(e.weight, 3)}, similarity ${fmt(e.similarity, 4)}` },
      el('span', { text: e.pair.join('+') }), el('div', {}, fill), el('span', { text: `${Math.round(share * 100)}%` })));
  });
  return box;
}

class Card {
  constructor(hit) {
    this.hit = hit;
    this.root = el('article', { class: 'card', 'data-motion': hit.motion, 'data-frame': '0' });
    this.canvas = el('canvas', { width: '320', height: '240', 'aria-label': 'animated stick figure' });
    this.fig = new Figure(this.canvas);
    figures.add(this.fig);
    this.play = el('button', { type: 'button', class: 'play', 'aria-label': 'play', text: '▶' });
    this.scrub = el('input', { type: 'range', class: 'scrub', min: '0', max: '0', value: '0', 'aria-label': 'frame' });
    this.title = el('h3');
    this.meta = el('p', { class: 'meta' });
    this.explain = el('div');
    this.timeline = el('div', { class: 'timeline', 'aria-label': 'take timeline' });
    this.download = el('a', { class: 'download', download: '' , text: 'download BVH' });
    this.like = el('button', { type: 'button', class: 'like', text: 'more like this' });
    this.links = el('div', { class: 'links' }, this.download, this.like);
    this.root.append(this.canvas, el('div', { class: 'controls' }, this.play, this.scrub), this.title, this.meta,
      this.explain, this.timeline, this.links);
    this.play.addEventListener('click', () => { this.fig.togglePin(); this.syncButton(); });
    this.like.addEventListener('click', () => runLike(this.id));
    this.canvas.addEventListener('pointerup', () => setTimeout(() => this.syncButton(), 0));
    this.scrub.addEventListener('input', () => { this.fig.pinned = this.fig.playing = false; this.fig.setFrame(+this.scrub.value); this.syncButton(); });
    this.fig.listeners.push((f) => {
      this.scrub.value = String(f);
      this.root.dataset.frame = String(f);
      this.movePlayhead();
    });
  }

  syncButton() { this.play.textContent = this.fig.pinned ? '❚❚' : '▶'; this.root.dataset.playing = this.fig.pinned ? '1' : '0'; }

  /** Shows motion `id`: the search hit itself, or another motion of the take (timeline jump). */
  async show(id, hit) {
    this.id = id;
    this.root.dataset.motion = id;
    const skeleton = $('skeleton').value;
    const detail = hit ? null : await api(`/api/motions/${id}`);
    const m = hit || {
      motion: id, take: detail.motion.take, collection: detail.motion.collection, take_stem: detail.take.stem,
      start_frame: detail.motion.start_frame, end_frame: detail.motion.end_frame, label: detail.motion.name || (detail.motion.source === 'auto' ? 'auto candidate' : 'unnamed take'),
      seconds: (detail.motion.end_frame - detail.motion.start_frame + 1) / (detail.take.fps || 30), score: NaN, source: detail.motion.source,
    };
    this.motion = m;
    this.title.textContent = m.label;
    const frames = m.end_frame - m.start_frame + 1;
    this.meta.replaceChildren(`${m.collection} · ${m.take_stem} (take ${m.take}) · frames ${m.start_frame}–${m.end_frame} (${frames}) · ${fmt(m.seconds, 1)} s · `,
      hit ? el('span', { class: 'score', title: `raw score ${fmt(m.score)}`, text: m.strength == null ? `score ${fmt(m.score)}` : `match ${fmt(m.strength, 0)}` })
        : el('span', { class: 'muted', text: 'not a hit of this query' }),
      ` · motion ${id}`,
      hit && hit.candidate ? ` · candidate ${hit.candidate.motion} inside (frames ${hit.candidate.start_frame}–${hit.candidate.end_frame})` : '');
    this.explain.replaceChildren(hit ? explainBars(hit) : '');
    this.download.href = `/api/motions/${id}/export.bvh${skeleton === 'source' ? '?skeleton=source' : ''}`;
    this.download.setAttribute('download', `motion_${id}.bvh`);
    let data;
    try {
      data = await api(`/api/motions/${id}/frames?fps=${PAGE_FPS}&skeleton=${skeleton}`);
    } catch (e) {
      if (skeleton !== 'source') throw e;
      data = await api(`/api/motions/${id}/frames?fps=${PAGE_FPS}`); // a sensor take has no source skeleton
    }
    this.data = data;
    this.fig.setData(data);
    this.scrub.max = String(Math.max(0, data.frames.length - 1));
    this.scrub.value = '0';
    this.root.dataset.frame = '0';
    this.root.dataset.frames = String(data.frames.length);
    await this.loadTimeline(m.take);
  }

  async loadTimeline(take) {
    if (this.timelineTake !== take) {
      this.tl = await api(`/api/takes/${take}/timeline`);
      this.timelineTake = take;
    }
    const total = Math.max(1, this.tl.take.frames);
    this.timeline.replaceChildren();
    for (const s of this.tl.motions) {
      const seg = el('div', { class: `seg ${s.source}${s.motion === this.id ? ' current' : ''}`, title: `${s.label}: frames ${s.start_frame}–${s.end_frame}`, 'data-motion': s.motion });
      seg.style.left = `${(100 * s.start_frame) / total}%`;
      seg.style.width = `${(100 * (s.end_frame - s.start_frame + 1)) / total}%`;
      seg.addEventListener('click', () => this.jump(s.motion));
      this.timeline.append(seg);
    }
    this.playhead = el('div', { class: 'playhead' });
    this.timeline.append(this.playhead);
    this.movePlayhead();
  }

  movePlayhead() {
    if (!this.playhead || !this.tl || !this.data) return;
    const f = this.motion.start_frame + this.fig.frame * (this.data.step || 1);
    this.playhead.style.left = `${(100 * f) / Math.max(1, this.tl.take.frames)}%`;
  }

  async jump(id) {
    if (id === this.id) return;
    const hit = currentHits.find((h) => h.motion === id) || null;
    try { await this.show(id, hit); } catch (e) { notice(e.message, true); }
  }
}

// ---------- search ----------
let currentHits = [];
let likeOf = null; // the motion of a "more like this" search, null for words
let searchSeq = 0;
let timer = null;
function scheduleSearch() { clearTimeout(timer); timer = setTimeout(runSearch, 350); }

function describe(out) {
  const parts = [];
  const pairs = out.classes.filter((c) => c.kind !== 'word').map((c) => c.words.join('+'));
  const singles = out.classes.filter((c) => c.kind === 'word').map((c) => c.words.join(''));
  if (pairs.length) parts.push(`pairs ${pairs.join(', ')}`);
  if (singles.length) parts.push(`single words ${singles.join(', ')}`);
  if (!parts.length) parts.push('no known words');
  for (const c of out.corrections) parts.push(`read ${c.from} → ${c.to}`);
  for (const w of out.unknown_words) {
    const s = out.suggestions[w];
    const r = (out.related || {})[w];
    if (s) parts.push(`unknown ${w} (did you mean ${s.join(', ')}?)`);
    else if (r) parts.push(`no motion is named “${w}”; closest in meaning: ${r.join(', ')}`);
    else parts.push(`no motion is named “${w}”`);
  }
  if ((out.matched_names_total || 0) > 1) {
    const shown = out.matched_names.slice(0, 4).map((m) => `${m.name} (${m.count}, ${m.collections.join('+')})`);
    const more = out.matched_names_total - shown.length;
    parts.push(`names matched: ${shown.join(', ')}${more > 0 ? ` and ${more} more` : ''}`);
  }
  const n = out.hits.length;
  const what = n ? `${n} hits for “${out.query}”` : `no hits for “${out.query}”`;
  return `${what}: ${parts.join('; ')} · ${fmt(out.took_ms, 1)} ms`;
}

/** The selectors' search parameters, with `q` or `like` first. */
function searchParams(first) {
  const params = new URLSearchParams({ ...first, part: $('part').value, source: $('source').value, top: String(TOP), explain: '1' });
  if ($('collection').value) params.append('in', $('collection').value);
  return params;
}

/** "More like this": the motions most alike motion `id` (the motion itself left out). */
async function runLike(id) {
  clearTimeout(timer);
  likeOf = id;
  await showResults(searchParams({ like: String(id) }), (out) =>
    `${out.hits.length} hits like motion ${id} · ${fmt(out.took_ms, 1)} ms`);
}

async function runSearch() {
  clearTimeout(timer);
  const q = $('q').value.trim();
  if (!q) return;
  likeOf = null;
  await showResults(searchParams({ q }), describe);
}

/** Runs the search of `params` and shows its hits as cards, `summarise` saying what was found. */
async function showResults(params, summarise) {
  const seq = ++searchSeq;
  let out;
  try {
    out = await api(`/api/search?${params}`);
  } catch (e) {
    if (seq !== searchSeq) return;
    notice(e.status === 503 ? e.message : `search failed: ${e.message}`, e.status !== 503);
    return;
  }
  if (seq !== searchSeq) return;
  notice('');
  currentHits = out.hits;
  $('summary').textContent = summarise(out);
  document.body.dataset.like = likeOf === null ? '' : String(likeOf);
  const grid = $('grid');
  for (const f of figures) figures.delete(f);
  grid.replaceChildren();
  if (!out.hits.length) {
    grid.append(el('p', { class: 'muted', text: out.classes.length || out.like ? 'No hits among the selected motions.' : 'No query word is known: try a suggested word.' }));
  }
  const cards = out.hits.map((h) => new Card(h));
  for (const c of cards) grid.append(c.root);
  await Promise.all(cards.map((c) => c.show(c.hit.motion, c.hit).catch((e) => c.meta.append(el('span', { class: 'muted', text: ` (${e.message})` })))));
  if (seq === searchSeq) document.body.dataset.results = String(cards.length);
}

// ---------- start ----------
async function loadCollections() {
  const sel = $('collection'), list = $('collection-list');
  try {
    const { collections } = await api('/api/collections');
    list.replaceChildren();
    for (const c of collections) {
      sel.append(el('option', { value: c.name, text: c.name }));
      const li = el('li', {}, c.name, el('small', { text: `${c.takes} takes · ${c.basic_motions} motions · ${c.frames} frames` }));
      li.addEventListener('click', () => { sel.value = c.name; runSearch(); });
      list.append(li);
    }
    if (!collections.length) list.append(el('li', { class: 'muted', text: 'none yet' }));
  } catch (e) {
    list.replaceChildren(el('li', { class: 'muted', text: e.message }));
  }
}

async function start() {
  try {
    const s = await api('/api/status');
    if (!s.ready) notice(s.message);
  } catch (e) { notice(e.message, true); }
  await Promise.all([loadCollections(), loadVocabulary()]);
  const q = $('q');
  q.addEventListener('input', () => { showSuggestions(); scheduleSearch(); });
  q.addEventListener('keydown', (e) => {
    if (e.key === 'ArrowDown' && moveSuggestion(1)) e.preventDefault();
    else if (e.key === 'ArrowUp' && moveSuggestion(-1)) e.preventDefault();
    else if ((e.key === 'Tab' || e.key === 'Enter') && suggestIndex >= 0) {
      e.preventDefault();
      complete($('suggest').children[suggestIndex].firstChild.textContent);
    } else if (e.key === 'Escape') $('suggest').hidden = true;
  });
  q.addEventListener('blur', () => { $('suggest').hidden = true; });
  $('search').addEventListener('submit', (e) => { e.preventDefault(); $('suggest').hidden = true; runSearch(); });
  for (const id of ['part', 'source', 'collection', 'skeleton']) {
    $(id).addEventListener('change', async () => {
      if (id === 'part') await loadVocabulary();
      if (likeOf !== null) runLike(likeOf); else runSearch();
    });
  }
  const initial = new URLSearchParams(location.search).get('q');
  if (initial) { q.value = initial; runSearch(); }
  document.body.dataset.ready = '1';
}

// Self-checks for the browser test (and for a person in the console).
window.buyofuCheck = {
  /** Pixels of card i's canvas that differ from the background. */
  ink(i) {
    const c = document.querySelectorAll('.card canvas')[i];
    if (!c) return -1;
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let k = 0; k < d.length; k += 4) {
      if (Math.abs(d[k] - BACKGROUND[0]) + Math.abs(d[k + 1] - BACKGROUND[1]) + Math.abs(d[k + 2] - BACKGROUND[2]) > 30) n++;
    }
    return n;
  },
  /** Camera [yaw, pitch] of card i, radians. */
  camera(i) { const c = document.querySelectorAll('.card canvas')[i]; return c && c.figure ? [c.figure.yaw, c.figure.pitch] : null; },
  /** Current frame of card i. */
  frame(i) { const c = document.querySelectorAll('.card')[i]; return c ? +c.dataset.frame : -1; },
};

start();
