// treedyn replay viewer: a Canvas 2D renderer for the data that treedyn.replay.write_html embeds
// (the JSON block with id "treedyn-data"). Painter's algorithm (triangles sorted by
// depth, far to near), flat Lambert shading, a ground grid, an orbit camera and playback controls.
// Written for treedyn; no WebGL, no libraries, no network.
(function () {
  "use strict";

  var D = JSON.parse(document.getElementById("treedyn-data").textContent);

  function bytes(s) {
    var bin = atob(s), n = bin.length, u = new Uint8Array(n);
    for (var i = 0; i < n; i++) u[i] = bin.charCodeAt(i);
    return u.buffer;
  }

  // ---------------------------------------------------------------- data
  var times = Float64Array.from(D.times);
  var nF = times.length;
  var t0 = times[0], tEnd = times[nF - 1], duration = tEnd - t0;
  var nL = D.links.length;
  var poses = new Float32Array(bytes(D.poses)); // [frame][link][R row-major 9, t 3]
  var stickPts = new Float32Array(bytes(D.stick.points)); // [frame][point][3]
  var nP = D.stick.names.length;
  var edges = D.stick.edges;
  var fallbackSet = {};
  D.stick.fallback.forEach(function (i) { fallbackSet[i] = true; });
  var fallbackEdges = edges.filter(function (e) { return fallbackSet[e[0]]; });

  var geoms = D.geoms.map(function (g) {
    var v = new Float32Array(bytes(g.v));
    var idx = g.u32 ? new Uint32Array(bytes(g.i)) : new Uint16Array(bytes(g.i));
    return { v: v, i: idx, nv: v.length / 3, nt: idx.length / 3, cull: g.cull };
  });

  var LEVELS = 64, SMAX = 1.15; // shading levels cover intensities 0..SMAX
  function styles(rgba) {
    var out = [];
    for (var k = 0; k < LEVELS; k++) {
      var s = SMAX * k / (LEVELS - 1);
      var r = Math.round(255 * Math.min(1, rgba[0] * s));
      var g = Math.round(255 * Math.min(1, rgba[1] * s));
      var b = Math.round(255 * Math.min(1, rgba[2] * s));
      out.push(rgba[3] < 1 ? "rgba(" + r + "," + g + "," + b + "," + rgba[3] + ")" : "rgb(" + r + "," + g + "," + b + ")");
    }
    return out;
  }

  var totalV = 0, totalT = 0;
  var parts = D.parts.map(function (p) {
    var g = geoms[p.geom], m = p.m;
    var det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) + m[2] * (m[4] * m[9] - m[5] * m[8]);
    var part = {
      link: p.link, g: g, m: m, flip: det < 0, vOff: totalV, tOff: totalT,
      styles: styles(p.rgba), translucent: p.rgba[3] < 1
    };
    totalV += g.nv;
    totalT += g.nt;
    return part;
  });
  var triPart = new Uint16Array(totalT);
  parts.forEach(function (p, k) { triPart.fill(k, p.tOff, p.tOff + p.g.nt); });

  var cam = new Float32Array(totalV * 3); // camera-space vertices
  var scr = new Float32Array(totalV * 2); // screen coordinates
  var keys = new Float64Array(totalT);
  var drawTri = new Int32Array(totalT);
  var drawLevel = new Uint8Array(totalT);
  var drawDepth = new Float64Array(totalT);

  // ---------------------------------------------------------------- page
  var canvas = document.getElementById("canvas");
  var ctx = canvas.getContext("2d");
  var playBtn = document.getElementById("play");
  var slider = document.getElementById("time");
  var label = document.getElementById("time-label");
  var stickBtn = document.getElementById("stick");
  var meshBtn = document.getElementById("meshes");
  var resetBtn = document.getElementById("reset");

  var state = {
    time: t0, frame: 0, playing: nF > 1 && duration > 0,
    stick: parts.length === 0, meshes: parts.length > 0,
    az: 0, el: 0, dist: 1, target: [0, 0, 0], fov: 40 * Math.PI / 180,
    width: 1, height: 1, dpr: 1, lastMs: 0
  };

  var bb = D.bbox;
  var center = [(bb[0] + bb[3]) / 2, (bb[1] + bb[4]) / 2, (bb[2] + bb[5]) / 2];
  var radius = Math.max(0.05, 0.5 * Math.hypot(bb[3] - bb[0], bb[4] - bb[1], bb[5] - bb[2]));
  var groundZ = bb[5] <= 1e-6 ? bb[2] : 0; // the z = 0 plane, unless all hangs below it

  function resetView() {
    state.target = center.slice();
    state.az = 35 * Math.PI / 180;
    state.el = 22 * Math.PI / 180;
    var aspect = state.width / Math.max(1, state.height);
    var half = Math.min(state.fov / 2, Math.atan(Math.tan(state.fov / 2) * aspect));
    state.dist = radius / Math.sin(half) * 1.05;
  }

  // grid spacing: a round number giving some 10-20 lines over the robot
  var span = Math.max(bb[3] - bb[0], bb[4] - bb[1], radius) * 1.6 + 0.2;
  var step = Math.pow(10, Math.floor(Math.log10(span / 10)));
  if (span / step > 40) step *= 5; else if (span / step > 20) step *= 2;
  var gx0 = Math.floor((center[0] - span / 2) / step) * step, gx1 = Math.ceil((center[0] + span / 2) / step) * step;
  var gy0 = Math.floor((center[1] - span / 2) / step) * step, gy1 = Math.ceil((center[1] + span / 2) / step) * step;

  // ---------------------------------------------------------------- camera
  var V = new Float64Array(12); // world -> camera: rows right, up, forward; translation
  var focal = 1, cx = 0, cy = 0, near = 0.01;

  function updateCamera() {
    var ce = Math.cos(state.el), se = Math.sin(state.el), ca = Math.cos(state.az), sa = Math.sin(state.az);
    var eye = [state.target[0] + state.dist * ce * ca, state.target[1] + state.dist * ce * sa, state.target[2] + state.dist * se];
    var f = [-ce * ca, -ce * sa, -se];
    var r = [f[1], -f[0], 0]; // f x z
    var rn = Math.hypot(r[0], r[1]) || 1;
    r[0] /= rn; r[1] /= rn;
    var u = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
    var rows = [r, u, f];
    for (var i = 0; i < 3; i++) {
      V[4 * i] = rows[i][0]; V[4 * i + 1] = rows[i][1]; V[4 * i + 2] = rows[i][2];
      V[4 * i + 3] = -(rows[i][0] * eye[0] + rows[i][1] * eye[1] + rows[i][2] * eye[2]);
    }
    focal = (state.height / 2) / Math.tan(state.fov / 2);
    cx = state.width / 2; cy = state.height / 2;
    near = Math.max(1e-4, state.dist * 1e-3);
  }

  function toCam(x, y, z, out) {
    out[0] = V[0] * x + V[1] * y + V[2] * z + V[3];
    out[1] = V[4] * x + V[5] * y + V[6] * z + V[7];
    out[2] = V[8] * x + V[9] * y + V[10] * z + V[11];
    return out;
  }

  // ---------------------------------------------------------------- drawing
  var LIGHT = (function () { var l = [-0.35, 0.55, -0.75], n = Math.hypot(l[0], l[1], l[2]); return [l[0] / n, l[1] / n, l[2] / n]; })();
  var AMBIENT = 0.4, DIFFUSE = 0.64;

  function line3(a, b, style, width) {
    var p = toCam(a[0], a[1], a[2], [0, 0, 0]), q = toCam(b[0], b[1], b[2], [0, 0, 0]);
    if (p[2] < near && q[2] < near) return;
    if (p[2] < near || q[2] < near) { // clip against the near plane
      var s = (near - p[2]) / (q[2] - p[2]);
      var c = [p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), near];
      if (p[2] < near) p = c; else q = c;
    }
    ctx.strokeStyle = style;
    ctx.lineWidth = width;
    ctx.beginPath();
    ctx.moveTo(cx + focal * p[0] / p[2], cy - focal * p[1] / p[2]);
    ctx.lineTo(cx + focal * q[0] / q[2], cy - focal * q[1] / q[2]);
    ctx.stroke();
  }

  function drawGrid() {
    var eps = step * 1e-6;
    for (var x = gx0; x <= gx1 + eps; x += step) {
      var major = Math.abs(x) < eps;
      line3([x, gy0, groundZ], [x, gy1, groundZ], major ? "#a9afb8" : "#d3d7dd", major ? 1.2 : 1);
    }
    for (var y = gy0; y <= gy1 + eps; y += step) {
      var major2 = Math.abs(y) < eps;
      line3([gx0, y, groundZ], [gx1, y, groundZ], major2 ? "#a9afb8" : "#d3d7dd", major2 ? 1.2 : 1);
    }
    var a = Math.max(step, radius * 0.15);
    line3([0, 0, groundZ], [a, 0, groundZ], "#d0473f", 2);
    line3([0, 0, groundZ], [0, a, groundZ], "#3f9d4a", 2);
    line3([0, 0, groundZ], [0, 0, groundZ + a], "#3f63c8", 2);
  }

  function drawMeshes() {
    var base = state.frame * nL * 12;
    var nDraw = 0;
    var dMin = Infinity, dMax = -Infinity;
    for (var k = 0; k < parts.length; k++) {
      var p = parts[k], P = base + p.link * 12, m = p.m;
      // world placement of the part: W = pose(link) * m
      var R0 = poses[P], R1 = poses[P + 1], R2 = poses[P + 2], R3 = poses[P + 3], R4 = poses[P + 4], R5 = poses[P + 5];
      var R6 = poses[P + 6], R7 = poses[P + 7], R8 = poses[P + 8], T0 = poses[P + 9], T1 = poses[P + 10], T2 = poses[P + 11];
      var W = [
        R0 * m[0] + R1 * m[4] + R2 * m[8], R0 * m[1] + R1 * m[5] + R2 * m[9], R0 * m[2] + R1 * m[6] + R2 * m[10], R0 * m[3] + R1 * m[7] + R2 * m[11] + T0,
        R3 * m[0] + R4 * m[4] + R5 * m[8], R3 * m[1] + R4 * m[5] + R5 * m[9], R3 * m[2] + R4 * m[6] + R5 * m[10], R3 * m[3] + R4 * m[7] + R5 * m[11] + T1,
        R6 * m[0] + R7 * m[4] + R8 * m[8], R6 * m[1] + R7 * m[5] + R8 * m[9], R6 * m[2] + R7 * m[6] + R8 * m[10], R6 * m[3] + R7 * m[7] + R8 * m[11] + T2
      ];
      // camera placement C = V * W
      var C = new Float64Array(12);
      for (var i = 0; i < 3; i++) {
        for (var j = 0; j < 4; j++) {
          C[4 * i + j] = V[4 * i] * W[j] + V[4 * i + 1] * W[4 + j] + V[4 * i + 2] * W[8 + j] + (j === 3 ? V[4 * i + 3] : 0);
        }
      }
      var v = p.g.v, nv = p.g.nv, o = p.vOff;
      for (var a = 0; a < nv; a++) {
        var x = v[3 * a], y = v[3 * a + 1], z = v[3 * a + 2];
        var X = C[0] * x + C[1] * y + C[2] * z + C[3];
        var Y = C[4] * x + C[5] * y + C[6] * z + C[7];
        var Z = C[8] * x + C[9] * y + C[10] * z + C[11];
        var q = 3 * (o + a);
        cam[q] = X; cam[q + 1] = Y; cam[q + 2] = Z;
        if (Z > near) { scr[2 * (o + a)] = cx + focal * X / Z; scr[2 * (o + a) + 1] = cy - focal * Y / Z; }
      }
      var idx = p.g.i, nt = p.g.nt, cull = p.g.cull, flip = p.flip;
      for (var t = 0; t < nt; t++) {
        var ia = 3 * (o + idx[3 * t]), ib = 3 * (o + idx[3 * t + 1]), ic = 3 * (o + idx[3 * t + 2]);
        var az = cam[ia + 2], bz = cam[ib + 2], cz = cam[ic + 2];
        if (az <= near || bz <= near || cz <= near) continue;
        var ax = cam[ia], ay = cam[ia + 1];
        var ux = cam[ib] - ax, uy = cam[ib + 1] - ay, uz = bz - az;
        var wx = cam[ic] - ax, wy = cam[ic + 1] - ay, wz = cz - az;
        // camera axes (right, up, forward) are left-handed: the outward normal is w x u here
        var nx = wy * uz - wz * uy, ny = wz * ux - wx * uz, nz = wx * uy - wy * ux;
        var towards = nx * ax + ny * ay + nz * az < 0; // the normal points at the eye
        if (cull && towards === flip) continue; // a back face of a closed mesh
        if (!towards) { nx = -nx; ny = -ny; nz = -nz; } // two-sided shading
        var nn = Math.sqrt(nx * nx + ny * ny + nz * nz);
        if (!(nn > 0)) continue;
        var lam = (nx * LIGHT[0] + ny * LIGHT[1] + nz * LIGHT[2]) / nn;
        var s = AMBIENT + DIFFUSE * (lam > 0 ? lam : 0);
        var d = az + bz + cz;
        if (d < dMin) dMin = d;
        if (d > dMax) dMax = d;
        drawTri[nDraw] = p.tOff + t;
        drawLevel[nDraw] = Math.min(LEVELS - 1, Math.round(s / SMAX * (LEVELS - 1)));
        drawDepth[nDraw] = d;
        nDraw++;
      }
    }
    if (nDraw === 0) return 0;
    // sort far to near: key = quantised (dMax - depth) * 2^22 + slot
    var SLOT = 4194304, scale = 16777215 / Math.max(1e-12, dMax - dMin);
    for (var n = 0; n < nDraw; n++) keys[n] = Math.floor((dMax - drawDepth[n]) * scale) * SLOT + n;
    var sorted = keys.subarray(0, nDraw);
    sorted.sort();
    // consecutive triangles of one colour are filled as one path (far fewer canvas calls, the
    // painter's order is kept); each triangle is grown by half a pixel to hide the
    // anti-aliasing seams between neighbours (cheaper than outlining them)
    var lastStyle = null, open = false, G = 0.5;
    for (var r = 0; r < nDraw; r++) {
      var slot = sorted[r] % SLOT;
      var tri = drawTri[slot];
      var part = parts[triPart[tri]];
      var lt = tri - part.tOff, pi = part.g.i, po = part.vOff;
      var A = 2 * (po + pi[3 * lt]), B = 2 * (po + pi[3 * lt + 1]), Cc = 2 * (po + pi[3 * lt + 2]);
      var style = part.styles[drawLevel[slot]];
      if (style !== lastStyle) {
        if (open) ctx.fill();
        ctx.fillStyle = style;
        lastStyle = style;
        ctx.beginPath();
        open = true;
      }
      var x0 = scr[A], y0 = scr[A + 1], x1 = scr[B], y1 = scr[B + 1], x2 = scr[Cc], y2 = scr[Cc + 1];
      if (!part.translucent) {
        var mx = (x0 + x1 + x2) / 3, my = (y0 + y1 + y2) / 3, l;
        l = G / (Math.sqrt((x0 - mx) * (x0 - mx) + (y0 - my) * (y0 - my)) + 1e-6); x0 += (x0 - mx) * l; y0 += (y0 - my) * l;
        l = G / (Math.sqrt((x1 - mx) * (x1 - mx) + (y1 - my) * (y1 - my)) + 1e-6); x1 += (x1 - mx) * l; y1 += (y1 - my) * l;
        l = G / (Math.sqrt((x2 - mx) * (x2 - mx) + (y2 - my) * (y2 - my)) + 1e-6); x2 += (x2 - mx) * l; y2 += (y2 - my) * l;
      }
      ctx.moveTo(x0, y0);
      ctx.lineTo(x1, y1);
      ctx.lineTo(x2, y2);
      ctx.closePath();
    }
    if (open) ctx.fill();
    return nDraw;
  }

  function drawStick(edgeList, dotsAll) {
    var base = state.frame * nP * 3;
    var pts = new Array(nP);
    var tmp = [0, 0, 0];
    function pt(i) {
      if (pts[i] === undefined) {
        var c = toCam(stickPts[base + 3 * i], stickPts[base + 3 * i + 1], stickPts[base + 3 * i + 2], tmp);
        pts[i] = c[2] > near ? [cx + focal * c[0] / c[2], cy - focal * c[1] / c[2]] : null;
      }
      return pts[i];
    }
    ctx.lineCap = "round";
    ctx.lineWidth = 3;
    ctx.strokeStyle = "rgba(230,120,20,0.95)";
    ctx.beginPath();
    edgeList.forEach(function (e) {
      var a = pt(e[0]), b = pt(e[1]);
      if (a && b) { ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); }
    });
    ctx.stroke();
    ctx.fillStyle = "#1d2733";
    var dotIdx = dotsAll ? null : Object.keys(fallbackSet).map(Number);
    var list = dotIdx || Array.from({ length: nP }, function (_, i) { return i; });
    ctx.beginPath();
    list.forEach(function (i) {
      var a = pt(i);
      if (a) { ctx.moveTo(a[0] + 4, a[1]); ctx.arc(a[0], a[1], 4, 0, 2 * Math.PI); }
    });
    ctx.fill();
  }

  function render() {
    var t = performance.now();
    ctx.setTransform(state.dpr, 0, 0, state.dpr, 0, 0);
    ctx.fillStyle = "#f4f5f7";
    ctx.fillRect(0, 0, state.width, state.height);
    updateCamera();
    drawGrid();
    var n = 0;
    if (state.meshes) n = drawMeshes();
    if (state.stick) drawStick(edges, true);
    else if (fallbackEdges.length || D.stick.fallback.length) drawStick(fallbackEdges, false);
    state.drawn = n;
    state.lastMs = performance.now() - t;
  }

  var pending = false;
  function requestRender() {
    if (pending || state.playing) return;
    pending = true;
    requestAnimationFrame(function () { pending = false; render(); });
  }

  // ---------------------------------------------------------------- time
  function frameAt(time) {
    var lo = 0, hi = nF - 1;
    if (time >= times[hi]) return hi;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (times[mid] <= time + 1e-9) lo = mid; else hi = mid;
    }
    return lo;
  }

  function showTime() {
    state.frame = frameAt(state.time);
    slider.value = String(state.time);
    label.textContent = times[state.frame].toFixed(3) + " / " + tEnd.toFixed(3) + " s";
  }

  function setTime(time) {
    state.time = Math.min(tEnd, Math.max(t0, Number(time)));
    showTime();
  }

  var lastTick = null;
  function tick(ts) {
    if (!state.playing) { lastTick = null; return; }
    if (lastTick !== null) {
      var dt = Math.min(0.25, (ts - lastTick) / 1000);
      var tt = state.time + dt;
      if (tt > tEnd) tt = t0 + ((tt - t0) % duration);
      state.time = tt;
      showTime();
    }
    lastTick = ts;
    render();
    requestAnimationFrame(tick);
  }

  function setPlaying(on) {
    on = !!on && nF > 1 && duration > 0;
    if (on === state.playing) return;
    state.playing = on;
    playBtn.textContent = on ? "Pause" : "Play";
    if (on) { lastTick = null; requestAnimationFrame(tick); } else requestRender();
  }

  // ---------------------------------------------------------------- controls
  function resize() {
    var r = canvas.getBoundingClientRect();
    state.dpr = window.devicePixelRatio || 1;
    state.width = Math.max(1, r.width);
    state.height = Math.max(1, r.height);
    canvas.width = Math.max(1, Math.round(r.width * state.dpr));
    canvas.height = Math.max(1, Math.round(r.height * state.dpr));
  }

  slider.min = String(t0);
  slider.max = String(nF > 1 ? tEnd : t0 + 1);
  slider.disabled = nF < 2;
  playBtn.disabled = !(nF > 1 && duration > 0);
  playBtn.textContent = state.playing ? "Pause" : "Play";

  slider.addEventListener("input", function () {
    setTime(slider.value);
    lastTick = null;
    render();
  });
  playBtn.addEventListener("click", function () { setPlaying(!state.playing); });
  function syncToggles() {
    stickBtn.setAttribute("aria-pressed", String(state.stick));
    meshBtn.setAttribute("aria-pressed", String(state.meshes));
  }
  stickBtn.addEventListener("click", function () { state.stick = !state.stick; syncToggles(); render(); });
  meshBtn.addEventListener("click", function () { state.meshes = !state.meshes; syncToggles(); render(); });
  meshBtn.disabled = parts.length === 0;
  resetBtn.addEventListener("click", function () { resetView(); render(); });
  document.addEventListener("keydown", function (e) {
    if (e.code === "Space" && e.target === document.body) { e.preventDefault(); setPlaying(!state.playing); }
  });

  var drag = null;
  canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
  canvas.addEventListener("pointerdown", function (e) {
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 || e.button === 1 };
    try { canvas.setPointerCapture(e.pointerId); } catch (err) { /* synthetic events */ }
    canvas.style.cursor = "grabbing";
  });
  canvas.addEventListener("pointermove", function (e) {
    if (!drag) return;
    var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan || e.shiftKey) {
      var k = state.dist / focal;
      for (var i = 0; i < 3; i++) state.target[i] += k * (-dx * V[i] + dy * V[4 + i]);
    } else {
      state.az -= dx * 0.008;
      state.el = Math.max(-1.55, Math.min(1.55, state.el + dy * 0.008));
    }
    requestRender();
  });
  function endDrag() { drag = null; canvas.style.cursor = "grab"; }
  canvas.addEventListener("pointerup", endDrag);
  canvas.addEventListener("pointercancel", endDrag);
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    var dy = e.deltaMode === 1 ? e.deltaY * 16 : e.deltaMode === 2 ? e.deltaY * 400 : e.deltaY;
    state.dist = Math.max(radius * 0.02, Math.min(radius * 200, state.dist * Math.exp(dy * 0.0015)));
    requestRender();
  }, { passive: false });
  window.addEventListener("resize", function () { resize(); render(); });

  if (D.warnings && D.warnings.length) {
    var box = document.createElement("details");
    box.id = "warnings";
    var sum = document.createElement("summary");
    sum.textContent = D.warnings.length + " warning" + (D.warnings.length > 1 ? "s" : "");
    box.appendChild(sum);
    var ul = document.createElement("ul");
    D.warnings.forEach(function (w) { var li = document.createElement("li"); li.textContent = w; ul.appendChild(li); });
    box.appendChild(ul);
    document.getElementById("view").appendChild(box);
  }

  resize();
  resetView();
  syncToggles();
  showTime();
  render();
  if (state.playing) requestAnimationFrame(tick);

  window.treedynViewer = {
    play: function () { setPlaying(true); },
    pause: function () { setPlaying(false); },
    setTime: function (time) { setTime(time); render(); },
    render: render,
    state: state,
    nFrames: nF,
    nParts: parts.length,
    nTriangles: totalT
  };
})();
