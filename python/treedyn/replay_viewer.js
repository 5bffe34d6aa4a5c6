// treedyn replay viewer: draws the data that treedyn.replay.write_html embeds (the JSON block with
// id "treedyn-data") with three.js (WebGL, depth buffer, lights, shadows; the vendored build is
// inlined before this script as the global THREE, OrbitControls included). Written for treedyn.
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
  var com = D.com ? new Float32Array(bytes(D.com)) : null; // [frame][3]
  var contacts = D.contacts ? {
    n: D.contacts.n,
    p: new Float32Array(bytes(D.contacts.points)), // [frame][contact][3], world
    f: new Float32Array(bytes(D.contacts.forces)), // [frame][contact][3], world, N
    scale: D.contacts.scale // m per N
  } : null;

  // ---------------------------------------------------------------- page
  var canvas = document.getElementById("canvas");
  var view = document.getElementById("view");
  var playBtn = document.getElementById("play");
  var speedSel = document.getElementById("speed");
  var slider = document.getElementById("time");
  var label = document.getElementById("time-label");
  var stickBtn = document.getElementById("stick");
  var meshBtn = document.getElementById("meshes");
  var followBtn = document.getElementById("follow");
  var resetBtn = document.getElementById("reset");

  function showProblem(text) {
    var box = document.getElementById("warnings");
    if (!box) {
      box = document.createElement("div");
      box.id = "warnings";
      view.appendChild(box);
    }
    var p = document.createElement("div");
    p.textContent = text;
    box.appendChild(p);
  }

  var renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    showProblem("This replay needs WebGL, which this browser did not give: " + e.message);
    window.treedynViewer = { error: String(e && e.message || e) };
    return;
  }
  renderer.shadowMap.enabled = true;
  renderer.shadowMap.type = THREE.PCFShadowMap;
  renderer.setPixelRatio(window.devicePixelRatio || 1);

  var scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  var camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  var controls = new THREE.OrbitControls(camera, canvas);
  controls.enableDamping = false;

  // the extent of the motion (grid, shadows) and of the first sample (camera framing)
  var bb = D.bbox, bb0 = D.bbox0;
  var center = new THREE.Vector3((bb0[0] + bb0[3]) / 2, (bb0[1] + bb0[4]) / 2, (bb0[2] + bb0[5]) / 2);
  var radius = Math.max(0.05, 0.5 * Math.hypot(bb0[3] - bb0[0], bb0[4] - bb0[1], bb0[5] - bb0[2]));
  var span = Math.max(bb[3] - bb[0], bb[4] - bb[1], 2 * radius) * 1.6 + 0.2;
  var groundZ = D.ground ? D.ground.height : (bb[5] <= 1e-6 ? bb[2] : 0); // z = 0 unless all hangs below

  // ---------------------------------------------------------------- lights, ground
  var hemi = new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 1.6);
  hemi.position.set(0, 0, 1);
  scene.add(hemi);
  var sun = new THREE.DirectionalLight(0xffffff, 2.2);
  sun.castShadow = true;
  sun.shadow.mapSize.set(2048, 2048);
  var mc = new THREE.Vector3((bb[0] + bb[3]) / 2, (bb[1] + bb[4]) / 2, (bb[2] + bb[5]) / 2);
  var mr = Math.max(0.1, 0.5 * Math.hypot(bb[3] - bb[0], bb[4] - bb[1], bb[5] - bb[2]));
  sun.position.set(mc.x + 0.6 * mr * 2, mc.y + 0.35 * mr * 2, mc.z + 1.6 * mr * 2);
  sun.target.position.copy(mc);
  var sc = sun.shadow.camera;
  sc.left = -1.3 * mr; sc.right = 1.3 * mr; sc.top = 1.3 * mr; sc.bottom = -1.3 * mr;
  sc.near = 0.01; sc.far = 8 * mr;
  sun.shadow.bias = -0.0005;
  sun.shadow.normalBias = 0.01 * mr;
  scene.add(sun);
  scene.add(sun.target);

  var step = Math.pow(10, Math.floor(Math.log10(span / 10)));
  if (span / step > 40) step *= 5; else if (span / step > 20) step *= 2;
  var nDiv = Math.max(2, Math.ceil(span / step));
  var gsize = nDiv * step;
  var gcx = Math.round(mc.x / step) * step, gcy = Math.round(mc.y / step) * step;
  var ground = new THREE.Mesh(new THREE.PlaneGeometry(gsize, gsize),
    new THREE.MeshStandardMaterial({ color: 0xe9ebee, roughness: 1, metalness: 0 }));
  ground.position.set(gcx, gcy, groundZ - 1e-4 * mr);
  ground.receiveShadow = true;
  scene.add(ground);
  var grid = new THREE.GridHelper(gsize, nDiv, 0x9aa0a8, 0xc8ccd2);
  grid.rotation.x = Math.PI / 2;
  grid.position.set(gcx, gcy, groundZ);
  scene.add(grid);

  // ---------------------------------------------------------------- links and their geometry
  var meshGeoms = D.geoms.map(function (g) {
    var geo = new THREE.BufferGeometry();
    geo.setAttribute("position", new THREE.BufferAttribute(new Float32Array(bytes(g.v)), 3));
    geo.setIndex(new THREE.BufferAttribute(g.u32 ? new Uint32Array(bytes(g.i)) : new Uint16Array(bytes(g.i)), 1));
    geo.computeVertexNormals();
    return { geo: geo, closed: g.closed };
  });
  var prims = {};
  function primitive(kind) {
    if (!prims[kind]) {
      var g;
      if (kind === "box") g = new THREE.BoxGeometry(1, 1, 1);
      else if (kind === "sphere") g = new THREE.SphereGeometry(1, 32, 16);
      else if (kind === "cylinder") { g = new THREE.CylinderGeometry(1, 1, 1, 32); g.rotateX(Math.PI / 2); }
      else throw new Error("unknown primitive " + kind);
      prims[kind] = g;
    }
    return prims[kind];
  }
  function capsule(r, len) { // along z, centred
    var g = new THREE.CapsuleGeometry(r, len, 8, 24);
    g.rotateX(Math.PI / 2);
    return g;
  }

  var M = new THREE.Matrix4();
  function setRowMajor34(obj, m) {
    M.set(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], 0, 0, 0, 1);
    obj.matrix.copy(M);
    obj.matrixWorldNeedsUpdate = true;
  }

  function setPose(obj, r) { // r: R row-major 9, t 3
    M.set(r[0], r[1], r[2], r[9], r[3], r[4], r[5], r[10], r[6], r[7], r[8], r[11], 0, 0, 0, 1);
    obj.matrix.copy(M);
    obj.matrixWorldNeedsUpdate = true;
  }

  var linkGroups = [];
  var geometryRoot = new THREE.Group();
  scene.add(geometryRoot);
  for (var l = 0; l < nL; l++) {
    var grp = new THREE.Group();
    grp.matrixAutoUpdate = false;
    grp.name = D.links[l].name;
    geometryRoot.add(grp);
    linkGroups.push(grp);
  }
  var triangles = 0;
  D.parts.forEach(function (p) {
    var rgba = p.rgba, geo, flat = false, closed = true;
    if (p.kind === "mesh") {
      geo = meshGeoms[p.geom].geo;
      closed = meshGeoms[p.geom].closed;
      flat = true;
    } else if (p.kind === "capsule") {
      geo = capsule(p.radius, p.length);
    } else {
      geo = primitive(p.kind);
    }
    var color = new THREE.Color().setRGB(rgba[0], rgba[1], rgba[2], THREE.SRGBColorSpace);
    var mat = new THREE.MeshStandardMaterial({
      color: color, roughness: 0.65, metalness: 0.05, flatShading: flat,
      transparent: rgba[3] < 1, opacity: rgba[3], side: closed ? THREE.FrontSide : THREE.DoubleSide
    });
    var mesh = new THREE.Mesh(geo, mat);
    mesh.matrixAutoUpdate = false;
    setRowMajor34(mesh, p.m);
    mesh.castShadow = rgba[3] >= 0.5;
    mesh.receiveShadow = true;
    linkGroups[p.link].add(mesh);
    triangles += (geo.index ? geo.index.count : geo.attributes.position.count) / 3;
  });

  // ---------------------------------------------------------------- overlays (drawn on top)
  var overlay = new THREE.Group();
  scene.add(overlay);
  var stickPos = new Float32Array(Math.max(1, edges.length) * 6);
  var stickGeo = new THREE.BufferGeometry();
  stickGeo.setAttribute("position", new THREE.BufferAttribute(stickPos, 3));
  var stickLines = new THREE.LineSegments(stickGeo,
    new THREE.LineBasicMaterial({ color: 0xd0452f, depthTest: false, transparent: true }));
  stickLines.renderOrder = 10;
  var jointPos = new Float32Array(nP * 3);
  var jointGeo = new THREE.BufferGeometry();
  jointGeo.setAttribute("position", new THREE.BufferAttribute(jointPos, 3));
  var jointPts = new THREE.Points(jointGeo,
    new THREE.PointsMaterial({ color: 0x222222, size: 5, sizeAttenuation: false, depthTest: false, transparent: true }));
  jointPts.renderOrder = 11;
  var stickGroup = new THREE.Group();
  stickGroup.add(stickLines);
  stickGroup.add(jointPts);
  overlay.add(stickGroup);
  // links whose meshes could not be read: their stick-figure edges stay visible with the geometry
  var fallbackSet = {};
  D.stick.fallback.forEach(function (i) { fallbackSet[i] = true; });
  var fbEdges = edges.filter(function (e) { return fallbackSet[e[0]] || fallbackSet[e[1]]; });
  var fbPos = new Float32Array(Math.max(1, fbEdges.length) * 6);
  var fbGeo = new THREE.BufferGeometry();
  fbGeo.setAttribute("position", new THREE.BufferAttribute(fbPos, 3));
  var fbLines = new THREE.LineSegments(fbGeo, new THREE.LineBasicMaterial({ color: 0x555555 }));
  overlay.add(fbLines);

  var comMarker = null;
  if (com) {
    comMarker = new THREE.Group();
    var cm = new THREE.Mesh(new THREE.SphereGeometry(0.025 * radius, 16, 8),
      new THREE.MeshBasicMaterial({ color: 0x10a040, depthTest: false, transparent: true }));
    cm.renderOrder = 12;
    comMarker.add(cm);
    var dropGeo = new THREE.BufferGeometry();
    dropGeo.setAttribute("position", new THREE.BufferAttribute(new Float32Array(6), 3));
    var drop = new THREE.LineSegments(dropGeo, new THREE.LineBasicMaterial({ color: 0x10a040, depthTest: false, transparent: true }));
    drop.renderOrder = 12;
    comMarker.userData = { ball: cm, drop: drop };
    overlay.add(comMarker);
    overlay.add(drop);
  }
  var arrows = [];
  if (contacts) {
    for (var c = 0; c < contacts.n; c++) {
      var a = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 1, 0xe07b00);
      a.line.material.depthTest = false; a.cone.material.depthTest = false;
      a.line.material.transparent = true; a.cone.material.transparent = true;
      a.line.renderOrder = 13; a.cone.renderOrder = 13;
      a.visible = false;
      overlay.add(a);
      arrows.push(a);
    }
  }

  // ---------------------------------------------------------------- state
  var state = {
    time: t0, frame: 0, playing: nF > 1 && duration > 0, speed: 1,
    stick: D.parts.length === 0, meshes: D.parts.length > 0,
    follow: D.base !== null && D.base !== undefined && D.moving,
    lastMs: 0, drawn: 0, triangles: triangles, webgl2: renderer.capabilities.isWebGL2,
    frames: 0
  };
  var basePos = new THREE.Vector3(), lastBase = null;

  function framePose(f) {
    for (var l = 0; l < nL; l++) setPose(linkGroups[l], poses.subarray((f * nL + l) * 12, (f * nL + l) * 12 + 12));
    var off = f * nP * 3;
    for (var k = 0; k < edges.length; k++) {
      var a = off + 3 * edges[k][0], b = off + 3 * edges[k][1];
      stickPos.set(stickPts.subarray(a, a + 3), 6 * k);
      stickPos.set(stickPts.subarray(b, b + 3), 6 * k + 3);
    }
    stickGeo.attributes.position.needsUpdate = true;
    stickGeo.computeBoundingSphere();
    jointPos.set(stickPts.subarray(off, off + 3 * nP));
    jointGeo.attributes.position.needsUpdate = true;
    jointGeo.computeBoundingSphere();
    for (k = 0; k < fbEdges.length; k++) {
      a = off + 3 * fbEdges[k][0]; b = off + 3 * fbEdges[k][1];
      fbPos.set(stickPts.subarray(a, a + 3), 6 * k);
      fbPos.set(stickPts.subarray(b, b + 3), 6 * k + 3);
    }
    fbGeo.attributes.position.needsUpdate = true;
    fbGeo.computeBoundingSphere();
    if (comMarker) {
      var x = com[3 * f], y = com[3 * f + 1], z = com[3 * f + 2];
      comMarker.userData.ball.position.set(x, y, z);
      var dp = comMarker.userData.drop.geometry.attributes.position;
      dp.array.set([x, y, z, x, y, groundZ]);
      dp.needsUpdate = true;
      comMarker.userData.drop.geometry.computeBoundingSphere();
    }
    if (contacts) {
      var dir = new THREE.Vector3();
      for (var c = 0; c < contacts.n; c++) {
        var o = (f * contacts.n + c) * 3;
        var fx = contacts.f[o], fy = contacts.f[o + 1], fz = contacts.f[o + 2];
        var mag = Math.hypot(fx, fy, fz);
        var arrow = arrows[c];
        if (!(mag > 1e-9) || !isFinite(contacts.p[o])) { arrow.visible = false; continue; }
        dir.set(fx / mag, fy / mag, fz / mag);
        arrow.position.set(contacts.p[o], contacts.p[o + 1], contacts.p[o + 2]);
        arrow.setDirection(dir);
        var len = Math.max(mag * contacts.scale, 1e-4);
        arrow.setLength(len, Math.min(0.3 * len, 0.08 * radius), Math.min(0.15 * len, 0.04 * radius));
        arrow.visible = true;
      }
    }
    if (D.base !== null && D.base !== undefined) {
      var q = off + 3 * D.base;
      basePos.set(stickPts[q], stickPts[q + 1], stickPts[q + 2]);
      if (state.follow && lastBase) {
        var d = basePos.clone().sub(lastBase);
        camera.position.add(d);
        controls.target.add(d);
        controls.update();
      }
      lastBase = basePos.clone();
    }
  }

  function frameAt(t) { // the last sample at or before t
    var lo = 0, hi = nF - 1;
    if (t >= times[hi]) return hi;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid;
    }
    return lo;
  }

  function resetView() {
    var az = 35 * Math.PI / 180, el = 22 * Math.PI / 180;
    var target = center.clone();
    if (D.base !== null && D.base !== undefined) {
      // framing the robot where it is now (a robot that travels is followed, not shrunk)
      var q = state.frame * nP * 3 + 3 * D.base, q0 = 3 * D.base;
      target.add(new THREE.Vector3(stickPts[q] - stickPts[q0], stickPts[q + 1] - stickPts[q0 + 1], stickPts[q + 2] - stickPts[q0 + 2]));
    }
    var aspect = camera.aspect;
    var half = Math.min(camera.fov / 2 * Math.PI / 180, Math.atan(Math.tan(camera.fov / 2 * Math.PI / 180) * aspect));
    var dist = radius / Math.sin(half) * 1.05;
    camera.position.set(target.x + dist * Math.cos(el) * Math.cos(az), target.y + dist * Math.cos(el) * Math.sin(az),
      target.z + dist * Math.sin(el));
    camera.near = Math.max(1e-4, dist * 1e-3);
    camera.far = dist * 20 + 4 * mr;
    camera.updateProjectionMatrix();
    controls.target.copy(target);
    controls.update();
  }

  function resize() {
    var w = Math.max(1, view.clientWidth), h = Math.max(1, view.clientHeight);
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }

  function render() {
    geometryRoot.visible = state.meshes;
    stickGroup.visible = state.stick;
    fbLines.visible = state.meshes && !state.stick && fbEdges.length > 0;
    renderer.render(scene, camera);
    state.drawn = renderer.info.render.triangles;
    state.frames++;
  }

  function fmt(t) { return (t - t0).toFixed(3) + " s"; }
  function setTime(t, fromSlider) {
    state.time = Math.min(Math.max(t, t0), tEnd);
    var f = frameAt(state.time);
    if (f !== state.frame || !state.posed) {
      state.frame = f;
      framePose(f);
      state.posed = true;
    }
    if (!fromSlider) slider.value = String(state.time - t0);
    label.textContent = fmt(state.time);
  }

  function setPlaying(p) {
    state.playing = p && nF > 1 && duration > 0;
    playBtn.textContent = state.playing ? "Pause" : "Play";
    state.lastMs = 0;
  }
  function setToggle(btn, on) { btn.setAttribute("aria-pressed", on ? "true" : "false"); }
  function setFollow(on) {
    state.follow = !!on && D.base !== null && D.base !== undefined;
    setToggle(followBtn, state.follow);
    lastBase = basePos.clone();
  }

  slider.max = String(Math.max(duration, 1e-9));
  slider.step = "any";
  slider.addEventListener("input", function () { setTime(t0 + parseFloat(slider.value), true); render(); });
  playBtn.addEventListener("click", function () {
    if (!state.playing && state.time >= tEnd) setTime(t0);
    setPlaying(!state.playing);
  });
  speedSel.addEventListener("change", function () { state.speed = parseFloat(speedSel.value) || 1; });
  stickBtn.addEventListener("click", function () { state.stick = !state.stick; setToggle(stickBtn, state.stick); render(); });
  meshBtn.addEventListener("click", function () { state.meshes = !state.meshes; setToggle(meshBtn, state.meshes); render(); });
  followBtn.addEventListener("click", function () { setFollow(!state.follow); render(); });
  resetBtn.addEventListener("click", function () { resetView(); render(); });
  if (D.base === null || D.base === undefined) followBtn.disabled = true;
  document.addEventListener("keydown", function (e) {
    if (e.key === " " && e.target === document.body) { e.preventDefault(); playBtn.click(); }
  });
  controls.addEventListener("change", function () { if (!state.playing) render(); });
  window.addEventListener("resize", function () { resize(); render(); });

  if (D.warnings.length) {
    var box = document.createElement("div");
    box.id = "warnings";
    var s = document.createElement("details");
    var sum = document.createElement("summary");
    sum.textContent = D.warnings.length + " warning" + (D.warnings.length > 1 ? "s" : "");
    s.appendChild(sum);
    var ul = document.createElement("ul");
    D.warnings.forEach(function (w) { var li = document.createElement("li"); li.textContent = w; ul.appendChild(li); });
    s.appendChild(ul);
    box.appendChild(s);
    view.appendChild(box);
  }

  resize();
  setTime(t0);
  resetView();
  setToggle(stickBtn, state.stick);
  setToggle(meshBtn, state.meshes);
  setFollow(state.follow);
  setPlaying(state.playing);
  render();

  function tick(ms) {
    if (state.playing) {
      if (state.lastMs) {
        var t = state.time + state.speed * (ms - state.lastMs) / 1000;
        if (t > tEnd) t = t0 + (t - tEnd) % Math.max(duration, 1e-9); // loop
        setTime(t);
      }
      state.lastMs = ms;
      render();
    }
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);

  // for tests and the console
  window.treedynViewer = {
    state: state, data: D, renderer: renderer, camera: camera, controls: controls, scene: scene,
    render: render,
    pause: function () { setPlaying(false); },
    play: function () { setPlaying(true); },
    setTime: function (t) { setTime(t0 + t); render(); },
    setFollow: function (on) { setFollow(on); render(); },
    setCamera: function (eye, target) {
      camera.position.set(eye[0], eye[1], eye[2]);
      controls.target.set(target[0], target[1], target[2]);
      camera.near = 0.01; camera.far = 100; camera.updateProjectionMatrix();
      controls.update(); render();
    },
    // canvas pixel (CSS px, from the top left) of a world point
    project: function (p) {
      var v = new THREE.Vector3(p[0], p[1], p[2]).project(camera);
      return [(v.x + 1) / 2 * canvas.clientWidth, (1 - v.y) / 2 * canvas.clientHeight, v.z];
    },
    cameraPosition: function () { return camera.position.toArray(); }
  };
})();
