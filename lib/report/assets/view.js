// instamap viewer page: the map of one run folder in three.js (r111, inlined
// above). The data comes from two script elements: instamap-meta (JSON) and
// instamap-points (base64 of the binary point blocks written by
// lib/report/view_page.cpp). URL hash options: mode=rgb|instance|class|p_o|
// confidence|stable, bg=0|1, traj=0|1, frustum=0|1, size=N, select=ID,
// page=report (the report part alone, e.g. to print it), bench=N (render N
// frames while orbiting and log the time per frame).
(function () {
  'use strict';
  var startTime = performance.now();

  var statusEl = document.getElementById('status');
  function showError(msg) {
    statusEl.textContent = 'error: ' + msg;
    statusEl.className = 'error';
  }
  window.addEventListener('error', function (e) { showError(e.message); });

  var meta = JSON.parse(document.getElementById('instamap-meta').textContent);
  var BACKGROUND = [128, 128, 128];
  var CLASS_PALETTE = [[31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189],
    [140, 86, 75], [227, 119, 194], [188, 189, 34], [23, 190, 207], [255, 187, 120], [152, 223, 138],
    [255, 152, 150], [197, 176, 213], [196, 156, 148], [247, 182, 210], [219, 219, 141], [158, 218, 229]];

  function el(tag, attrs, text) {
    var e = document.createElement(tag);
    if (attrs) Object.keys(attrs).forEach(function (k) { e.setAttribute(k, attrs[k]); });
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function fmt(v, digits) {
    if (v === undefined || v === null) return '-';
    if (typeof v !== 'number') return String(v);
    return v.toFixed(digits === undefined ? 1 : digits);
  }
  function rgbCss(c) { return 'rgb(' + c[0] + ',' + c[1] + ',' + c[2] + ')'; }

  // ---- points -------------------------------------------------------------
  function decodeBase64(text) {
    var s = atob(text.trim());
    var out = new Uint8Array(new ArrayBuffer(s.length + (4 - s.length % 4) % 4));
    for (var i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  var n = meta.points.count;
  var bytes = decodeBase64(document.getElementById('instamap-points').textContent);
  if (bytes.length < 18 * n) throw new Error('point data is truncated');
  var buf = bytes.buffer;
  var confidence = new Float32Array(buf, 0, n);
  var instance = new Uint32Array(buf, 4 * n, n);
  var quantised = new Uint16Array(buf, 8 * n, 3 * n);
  var rgb = new Uint8Array(buf, 14 * n, 3 * n);
  var pObject = new Uint8Array(buf, 17 * n, n);
  var lo = meta.points.box_min, hi = meta.points.box_max;
  var positions = new Float32Array(3 * n);
  for (var i = 0; i < n; i++) {
    for (var k = 0; k < 3; k++) {
      positions[3 * i + k] = lo[k] + (hi[k] - lo[k]) * quantised[3 * i + k] / 65535;
    }
  }
  var colours = new Uint8Array(3 * n);
  var stableConfidence = meta.stable_confidence !== undefined ? meta.stable_confidence : 10;

  // ---- scene --------------------------------------------------------------
  var container = document.getElementById('view');
  var renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setClearColor(0xffffff, 1);
  container.appendChild(renderer.domElement);
  var scene = new THREE.Scene();
  var v = meta.view;
  var radius = Math.max(v.radius || 1, 0.05);
  var camera = new THREE.PerspectiveCamera(v.fov_y_deg || 50, 1, radius * 0.002, radius * 200);
  camera.up.set(v.up[0], v.up[1], v.up[2]);
  var controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.screenSpacePanning = true;

  // Two draw ranges over shared attributes: background points first, then the
  // instances' points (the page orders them so), so background can be hidden.
  var positionAttr = new THREE.BufferAttribute(positions, 3);
  var colourAttr = new THREE.BufferAttribute(colours, 3, true);
  var material = new THREE.PointsMaterial({ size: 2, sizeAttenuation: false, vertexColors: THREE.VertexColors });
  function pointRange(start, count) {
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', positionAttr);
    g.setAttribute('color', colourAttr);
    g.setDrawRange(start, count);
    return new THREE.Points(g, material);
  }
  var nb = meta.points.background;
  var background = pointRange(0, nb);
  var objects = pointRange(nb, n - nb);
  background.frustumCulled = false;
  objects.frustumCulled = false;
  scene.add(background);
  // While the camera moves, a subset (every k-th point, at most ~250 k) is
  // drawn instead, so that the view follows the mouse even without a GPU
  // (software WebGL); the whole map is drawn again once it stops.
  var LOD_POINTS = 250000, lodStride = Math.max(1, Math.ceil(n / LOD_POINTS));
  function lodOf(start, count) {
    if (lodStride === 1 || count === 0) return null;
    var idx = new Uint32Array(Math.ceil(count / lodStride)), q = 0;
    for (var j = start; j < start + count; j += lodStride) idx[q++] = j;
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', positionAttr);
    g.setAttribute('color', colourAttr);
    g.setIndex(new THREE.BufferAttribute(idx, 1));
    var p = new THREE.Points(g, material);
    p.visible = false;
    p.frustumCulled = false;
    scene.add(p);
    return p;
  }
  var backgroundLod = lodOf(0, nb), objectsLod = lodOf(nb, n - nb);
  var moving = false, settle = null;
  scene.add(objects);

  var trajectories = new THREE.Group();
  var TRAJECTORY_COLOURS = { online: 0x333333, final: 0x0050c8 };
  (meta.trajectories || []).forEach(function (t) {
    if (t.positions.length < 6) return;
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(t.positions, 3));
    trajectories.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color: TRAJECTORY_COLOURS[t.name] || 0x333333 })));
  });
  scene.add(trajectories);

  var frustum = new THREE.Group();
  if (meta.frustum) {
    var f = meta.frustum, R = f.rotation, p = f.position, d = radius * 0.15;
    var corners = [[0, 0], [f.width, 0], [f.width, f.height], [0, f.height]].map(function (uv) {
      var x = (uv[0] - f.cx) / f.fx * d, y = (uv[1] - f.cy) / f.fy * d, z = d;
      return [p[0] + R[0] * x + R[1] * y + R[2] * z, p[1] + R[3] * x + R[4] * y + R[5] * z,
        p[2] + R[6] * x + R[7] * y + R[8] * z];
    });
    var seg = [];
    corners.forEach(function (c, j) {
      var nx = corners[(j + 1) % 4];
      seg.push(p[0], p[1], p[2], c[0], c[1], c[2], c[0], c[1], c[2], nx[0], nx[1], nx[2]);
    });
    var fg = new THREE.BufferGeometry();
    fg.setAttribute('position', new THREE.Float32BufferAttribute(seg, 3));
    frustum.add(new THREE.LineSegments(fg, new THREE.LineBasicMaterial({ color: 0xc00000 })));
  }
  scene.add(frustum);

  // ---- colour modes -------------------------------------------------------
  var selected = 0;  // page instance index (1-based), 0 = none
  function ramp(t) {  // dark blue -> teal -> yellow
    t = Math.min(1, Math.max(0, t));
    var a = [40, 30, 110], b = [30, 160, 140], c = [250, 220, 40];
    var lo2 = t < 0.5 ? a : b, hi2 = t < 0.5 ? b : c, s = t < 0.5 ? 2 * t : 2 * t - 1;
    return [lo2[0] + (hi2[0] - lo2[0]) * s, lo2[1] + (hi2[1] - lo2[1]) * s, lo2[2] + (hi2[2] - lo2[2]) * s];
  }
  function classColour(ci) { return ci <= 0 ? BACKGROUND : CLASS_PALETTE[(ci - 1) % CLASS_PALETTE.length]; }
  var modeEl = document.getElementById('mode');
  function colourFor(mode, j) {
    var g = instance[j];
    switch (mode) {
      case 'instance': return g === 0 ? BACKGROUND : meta.instances[g - 1].colour;
      case 'class': return g === 0 ? BACKGROUND : classColour(meta.instances[g - 1].class_index);
      case 'p_o': return ramp(pObject[j] / 255);
      case 'confidence': return ramp(confidence[j] / (2 * stableConfidence));
      case 'stable': return confidence[j] >= stableConfidence ? [40, 150, 70] : [235, 120, 30];
      default: return [rgb[3 * j], rgb[3 * j + 1], rgb[3 * j + 2]];
    }
  }
  function recolour() {
    var mode = modeEl.value;
    for (var j = 0; j < n; j++) {
      var c = colourFor(mode, j);
      if (selected && instance[j] !== selected) c = [c[0] * 0.25 + 191, c[1] * 0.25 + 191, c[2] * 0.25 + 191];
      colours[3 * j] = c[0];
      colours[3 * j + 1] = c[1];
      colours[3 * j + 2] = c[2];
    }
    colourAttr.needsUpdate = true;
    legend(mode);
    render();
  }
  function legend(mode) {
    var lg = document.getElementById('legend');
    lg.innerHTML = '';
    if (mode === 'p_o' || mode === 'confidence') {
      var canvas = el('canvas', { class: 'ramp', width: 120, height: 10 });
      var ctx = canvas.getContext('2d');
      for (var x = 0; x < 120; x++) { ctx.fillStyle = rgbCss(ramp(x / 119).map(Math.round)); ctx.fillRect(x, 0, 1, 10); }
      lg.appendChild(document.createTextNode('0'));
      lg.appendChild(canvas);
      lg.appendChild(document.createTextNode(mode === 'p_o' ? '1' : fmt(2 * stableConfidence, 0) + '+ (stable at ' + fmt(stableConfidence, 0) + ')'));
    } else if (mode === 'stable') {
      lg.innerHTML = '<span class="swatch" style="background:rgb(40,150,70)"></span> stable (confidence &ge; ' +
        fmt(stableConfidence, 0) + ') <span class="swatch" style="background:rgb(235,120,30)"></span> unstable';
    } else if (mode === 'class') {
      var seen = {};
      meta.instances.forEach(function (ins) {
        if (seen[ins.class_index]) return;
        seen[ins.class_index] = true;
        lg.appendChild(el('span', { class: 'swatch', style: 'background:' + rgbCss(classColour(ins.class_index)) }));
        lg.appendChild(document.createTextNode(' ' + ins.class + '  '));
      });
    }
  }

  // ---- camera -------------------------------------------------------------
  function setView(eye, target) {
    camera.position.set(eye[0], eye[1], eye[2]);
    controls.target.set(target[0], target[1], target[2]);
    controls.update();
    render();
  }
  function resetView() { setView(v.eye, v.target); }
  var flight = null;
  function flyTo(target, distance) {
    var dir = camera.position.clone().sub(controls.target).normalize();
    var t1 = new THREE.Vector3(target[0], target[1], target[2]);
    var e1 = t1.clone().add(dir.multiplyScalar(distance));
    flight = { e0: camera.position.clone(), t0: controls.target.clone(), e1: e1, t1: t1, start: performance.now() };
    setMoving(true);
    requestAnimationFrame(animate);
  }
  function animate(now) {
    if (!flight) return;
    var s = Math.min(1, (now - flight.start) / 400);
    s = s * s * (3 - 2 * s);
    camera.position.lerpVectors(flight.e0, flight.e1, s);
    controls.target.lerpVectors(flight.t0, flight.t1, s);
    controls.update();
    render();
    if (s < 1) {
      requestAnimationFrame(animate);
    } else {
      flight = null;
      setMoving(false);
    }
  }
  function resize() {
    var w = Math.max(1, container.clientWidth), h = Math.max(1, container.clientHeight);
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  }
  function render() {
    var showBackground = bgEl.checked;
    background.visible = showBackground && !(moving && backgroundLod);
    objects.visible = !(moving && objectsLod);
    if (backgroundLod) backgroundLod.visible = showBackground && moving;
    if (objectsLod) objectsLod.visible = moving;
    renderer.render(scene, camera);
  }
  function setMoving(on) {
    if (settle) clearTimeout(settle);
    settle = null;
    if (on) { moving = true; return; }
    settle = setTimeout(function () { moving = false; settle = null; render(); }, 150);
  }
  controls.addEventListener('change', render);
  controls.addEventListener('start', function () { setMoving(true); });
  controls.addEventListener('end', function () { setMoving(false); });
  window.addEventListener('resize', resize);

  // ---- panel --------------------------------------------------------------
  document.getElementById('title').textContent = meta.title;
  document.title = meta.title + ' - instamap';
  var rep = meta.report || {};
  var figures = document.getElementById('figures');
  function figure(name, value, cls) {
    var tr = el('tr');
    tr.appendChild(el('th', null, name));
    tr.appendChild(el('td', cls ? { class: cls } : null, value));
    figures.appendChild(tr);
  }
  if (rep.interrupted) figure('state', 'interrupted (results so far)', 'warn');
  if (rep.frames_processed !== undefined) figure('frames', fmt(rep.frames_processed, 0));
  if (rep.frames_lost !== undefined) figure('frames lost', fmt(rep.frames_lost, 0), rep.frames_lost > 0 ? 'warn' : null);
  if (rep.relocalisations && rep.relocalisations.length) {
    figure('relocalisations', rep.relocalisations.map(function (x) { return 'frame ' + x.resumed_at + ' (' + x.frames_lost + ' lost)'; }).join(', '));
  }
  if (rep.lost_at_end) figure('state at end', 'lost (tracking did not resume)', 'warn');
  if (rep.ate) figure('ATE RMSE', fmt(rep.ate.rmse * 100, 2) + ' cm (' + rep.ate.pairs + ' pairs)');
  figure('surfels', fmt(meta.points.in_map, 0) + (meta.points.count < meta.points.in_map ? ' (' + fmt(meta.points.count, 0) + ' shown)' : ''));
  if (rep.surfels) figure('stable surfels', fmt(rep.surfels.stable, 0));
  var times = rep.time_per_frame_ms || {};
  ['preprocess', 'predict', 'track', 'fuse', 'semantics', 'loop', 'total'].forEach(function (s) {
    if (times[s]) figure(s + ' (median)', fmt(times[s].median, 1) + ' ms');
  });
  if (times.total) figure('frame rate', fmt(1000 / times.total.median, 1) + ' fps');
  if (rep.sequence) figure('sequence', rep.sequence);

  var instEl = document.getElementById('instances');
  function instanceTable(parent, clickable) {
    if (!meta.semantic) { parent.appendChild(el('p', null, 'Geometry-only run (no detections): no instances.')); return; }
    if (meta.instances.length === 0) { parent.appendChild(el('p', null, 'No instances were output.')); return; }
    var table = el('table');
    var head = el('tr');
    ['', 'id', 'class', 'p', 'surfels', 'obs.'].forEach(function (h) { head.appendChild(el('th', null, h)); });
    table.appendChild(head);
    meta.instances.forEach(function (ins, j) {
      var tr = el('tr', { 'data-index': j + 1 });
      var sw = el('td');
      sw.appendChild(el('span', { class: 'swatch', style: 'background:' + rgbCss(ins.colour) }));
      tr.appendChild(sw);
      tr.appendChild(el('td', { class: 'num' }, ins.id));
      tr.appendChild(el('td', null, ins.class));
      tr.appendChild(el('td', { class: 'num' }, fmt(ins.top_prob, 2)));
      tr.appendChild(el('td', { class: 'num' }, fmt(ins.surfels, 0)));
      tr.appendChild(el('td', { class: 'num' }, fmt(ins.observations, 0)));
      if (clickable) tr.addEventListener('click', function () { select(selected === j + 1 ? 0 : j + 1, true); });
      table.appendChild(tr);
    });
    parent.appendChild(table);
  }
  instanceTable(instEl, true);
  function select(index, fly) {
    selected = index;
    Array.prototype.forEach.call(instEl.querySelectorAll('tr[data-index]'), function (tr) {
      tr.className = Number(tr.getAttribute('data-index')) === selected ? 'selected' : '';
    });
    recolour();
    if (fly && selected) {
      var ins = meta.instances[selected - 1];
      var c = [0, 1, 2].map(function (a) { return 0.5 * (ins.bbox_min[a] + ins.bbox_max[a]); });
      var size = Math.hypot(ins.bbox_max[0] - ins.bbox_min[0], ins.bbox_max[1] - ins.bbox_min[1], ins.bbox_max[2] - ins.bbox_min[2]);
      flyTo(c, Math.max(size * 2.5, radius * 0.05));
    }
  }

  // ---- report section -----------------------------------------------------
  var SVG = 'http://www.w3.org/2000/svg';
  function svgEl(tag, attrs) {
    var e = document.createElementNS(SVG, tag);
    Object.keys(attrs).forEach(function (k) { e.setAttribute(k, attrs[k]); });
    return e;
  }
  // series: [{name, x: [], y: [], colour}]; equal: same scale on both axes.
  function plot(parent, title, series, xLabel, yLabel, equal) {
    series = series.filter(function (s) { return s.x.length > 0; });
    if (series.length === 0) return;
    parent.appendChild(el('h2', null, title));
    var W = 720, H = equal ? 520 : 300, m = { l: 60, r: 140, t: 10, b: 40 };
    var x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    series.forEach(function (s) {
      s.x.forEach(function (x) { x0 = Math.min(x0, x); x1 = Math.max(x1, x); });
      s.y.forEach(function (y) { y0 = Math.min(y0, y); y1 = Math.max(y1, y); });
    });
    if (!equal) y0 = Math.min(0, y0);
    if (x1 - x0 < 1e-9) { x0 -= 1; x1 += 1; }
    if (y1 - y0 < 1e-9) { y0 -= 1; y1 += 1; }
    var pw = W - m.l - m.r, ph = H - m.t - m.b;
    if (equal) {  // one scale for both axes, centred
      var sc = Math.max((x1 - x0) / pw, (y1 - y0) / ph), cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
      x0 = cx - 0.5 * pw * sc; x1 = cx + 0.5 * pw * sc; y0 = cy - 0.5 * ph * sc; y1 = cy + 0.5 * ph * sc;
    }
    var svg = svgEl('svg', { width: W, height: H, viewBox: '0 0 ' + W + ' ' + H });
    svg.appendChild(svgEl('rect', { x: m.l, y: m.t, width: pw, height: ph, fill: 'none', stroke: '#999' }));
    function X(x) { return m.l + (x - x0) / (x1 - x0) * pw; }
    function Y(y) { return m.t + ph - (y - y0) / (y1 - y0) * ph; }
    function text(x, y, s, anchor) {
      var t = svgEl('text', { x: x, y: y, 'font-size': 11, 'text-anchor': anchor || 'middle', fill: '#333' });
      t.textContent = s;
      svg.appendChild(t);
    }
    text(m.l, H - 22, fmt(x0, equal ? 2 : 0), 'start');
    text(m.l + pw, H - 22, fmt(x1, equal ? 2 : 0), 'end');
    text(m.l + pw / 2, H - 6, xLabel);
    text(m.l - 6, m.t + ph, fmt(y0, equal ? 2 : 0), 'end');
    text(m.l - 6, m.t + 10, fmt(y1, equal ? 2 : 0), 'end');
    text(14, m.t + ph / 2, yLabel, 'start');
    series.forEach(function (s, j) {
      var pts = s.x.map(function (x, i) { return X(x).toFixed(1) + ',' + Y(s.y[i]).toFixed(1); }).join(' ');
      svg.appendChild(svgEl('polyline', { points: pts, fill: 'none', stroke: s.colour, 'stroke-width': 1.3 }));
      svg.appendChild(svgEl('line', { x1: W - m.r + 10, x2: W - m.r + 30, y1: m.t + 12 + 16 * j, y2: m.t + 12 + 16 * j, stroke: s.colour, 'stroke-width': 2 }));
      text(W - m.r + 36, m.t + 16 + 16 * j, s.name, 'start');
    });
    parent.appendChild(svg);
  }
  var imgs = document.getElementById('report-images');
  var imageNames = Object.keys(meta.images || {});
  if (imageNames.length) {
    imgs.appendChild(el('h2', null, 'Rendered views of the final map (overview pose)'));
    imageNames.forEach(function (name) { imgs.appendChild(el('img', { src: meta.images[name], alt: name, title: name })); });
  }
  // Top view: the trajectories projected on the plane orthogonal to up.
  var up = new THREE.Vector3(v.up[0], v.up[1], v.up[2]).normalize();
  var e1 = new THREE.Vector3(1, 0, 0);
  if (Math.abs(up.x) > 0.9) e1.set(0, 0, 1);
  e1.sub(up.clone().multiplyScalar(e1.dot(up))).normalize();
  var e2 = new THREE.Vector3().crossVectors(up, e1);
  plot(document.getElementById('report-trajectory'), 'Trajectory, top view (metres)', (meta.trajectories || []).map(function (t) {
    var xs = [], ys = [];
    for (var q = 0; q + 2 < t.positions.length; q += 3) {
      var pt = new THREE.Vector3(t.positions[q], t.positions[q + 1], t.positions[q + 2]);
      xs.push(pt.dot(e1));
      ys.push(pt.dot(e2));
    }
    return { name: t.name, x: xs, y: ys, colour: t.name === 'final' ? '#0050c8' : '#333' };
  }), 'horizontal axis 1', 'axis 2', true);
  var ft = meta.frame_times;
  if (ft && ft.frame) {
    var stageColours = { total_ms: '#000', track_ms: '#1f77b4', fuse_ms: '#ff7f0e', preprocess_ms: '#2ca02c', predict_ms: '#9467bd', semantics_ms: '#d62728', loop_ms: '#8c564b' };
    plot(document.getElementById('report-times'), 'Time per frame (ms)', Object.keys(stageColours).filter(function (c) { return ft[c]; }).map(function (c) {
      return { name: c.replace('_ms', ''), x: ft.frame, y: ft[c], colour: stageColours[c] };
    }), 'frame', 'ms', false);
  }
  var ri = document.getElementById('report-instances');
  ri.appendChild(el('h2', null, 'Instances'));
  instanceTable(ri, false);
  if (rep.lost && rep.lost.length) {
    ri.appendChild(el('h2', null, 'Lost frames'));
    var lt = el('table');
    rep.lost.forEach(function (l) {
      var tr = el('tr');
      tr.appendChild(el('td', { class: 'num' }, l.frame));
      tr.appendChild(el('td', null, l.reason));
      lt.appendChild(tr);
    });
    ri.appendChild(lt);
  }

  // ---- controls and start -------------------------------------------------
  var opts = {};
  location.hash.replace(/^#/, '').split('&').forEach(function (kv) {
    var s = kv.split('=');
    if (s[0]) opts[decodeURIComponent(s[0])] = decodeURIComponent(s[1] || '');
  });
  var bgEl = document.getElementById('show-background'), trEl = document.getElementById('show-trajectory');
  var frEl = document.getElementById('show-frustum'), sizeEl = document.getElementById('size');
  if (opts.mode && Array.prototype.some.call(modeEl.options, function (o) { return o.value === opts.mode; })) modeEl.value = opts.mode;
  else if (meta.semantic && meta.instances.length) modeEl.value = 'instance';
  if (opts.bg === '0') bgEl.checked = false;
  if (opts.traj === '0') trEl.checked = false;
  if (opts.frustum === '0') frEl.checked = false;
  if (opts.size) sizeEl.value = opts.size;
  function applyToggles() {
    trajectories.visible = trEl.checked;
    frustum.visible = frEl.checked;
    material.size = Number(sizeEl.value);
    document.getElementById('size-value').textContent = sizeEl.value;
    render();
  }
  [bgEl, trEl, frEl, sizeEl].forEach(function (e) { e.addEventListener('input', applyToggles); e.addEventListener('change', applyToggles); });
  modeEl.addEventListener('change', recolour);
  document.getElementById('reset').addEventListener('click', resetView);

  resize();
  camera.position.set(v.eye[0], v.eye[1], v.eye[2]);
  controls.target.set(v.target[0], v.target[1], v.target[2]);
  controls.update();
  applyToggles();
  var sel = Number(opts.select || 0), selIndex = 0;
  meta.instances.forEach(function (ins, j) { if (ins.id === sel) selIndex = j + 1; });
  if (selIndex) select(selIndex, false); else recolour();
  statusEl.textContent = fmt(n, 0) + ' points' + (n < meta.points.in_map ? ' of ' + fmt(meta.points.in_map, 0) : '') +
    ', ' + meta.instances.length + ' instances' + (rep.interrupted ? ' - run interrupted' : '');
  if (opts.page === 'report') document.getElementById('app').style.display = 'none';
  document.body.setAttribute('data-ready', '1');
  var readyMs = Math.round(performance.now() - startTime), sinceNavigation = Math.round(performance.now());
  var benchNote = '';
  if (opts.bench) {  // frames while orbiting: ms per rendered frame (reading a pixel back waits for it)
    var gl = renderer.getContext(), frames = Math.max(1, Number(opts.bench) || 20), pixel = new Uint8Array(4);
    var timeFrames = function () {
      render();  // warm-up: uploads and shader compilation
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      var t0 = performance.now();
      for (var b = 0; b < frames; b++) {
        var offset = camera.position.clone().sub(controls.target).applyAxisAngle(camera.up, 2 * Math.PI / frames);
        camera.position.copy(controls.target).add(offset);
        camera.lookAt(controls.target);
        render();
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      }
      return ((performance.now() - t0) / frames).toFixed(1);
    };
    benchNote = ', ' + timeFrames() + ' ms per frame';
    moving = true;
    benchNote += ', ' + timeFrames() + ' ms per frame while moving (every ' + lodStride + ' th point), over ' + frames;
    moving = false;
    resetView();
  }
  console.log('instamap-view: ready, ' + n + ' points, ' + meta.instances.length + ' instances, mode ' + modeEl.value +
    ', ' + readyMs + ' ms' + (opts.bench ? ' (' + sinceNavigation + ' ms after navigation start)' : '') + benchNote);
})();
