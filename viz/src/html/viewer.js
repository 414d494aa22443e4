// The episode viewer of signbot-viz (see viz/src/html/mod.rs for the data it reads). The poses
// are precomputed: this script decodes them and places meshes; it does no kinematics.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('episode-data').textContent);
  const frames = data.times.length;
  const nLinks = data.links.length;
  const nKeypoints = data.keypoint_names.length;

  // ---- URL fragment: t, view, play, flat, ghost, speed ----------------------------------
  const params = new URLSearchParams(location.hash.replace(/^#/, ''));
  const flat = params.get('flat') === '1';

  // ---- decoding -------------------------------------------------------------------------
  function int16(base64) {
    const bin = atob(base64);
    const view = new DataView(new ArrayBuffer(bin.length));
    for (let i = 0; i < bin.length; i++) view.setUint8(i, bin.charCodeAt(i));
    const out = new Int16Array(bin.length >> 1);
    for (let i = 0; i < out.length; i++) out[i] = view.getInt16(2 * i, true);
    return out;
  }
  // Little-endian f32 / u32 arrays (the meshes), read through a DataView as int16 is.
  function typed(base64, Kind, get) {
    const bin = atob(base64);
    const view = new DataView(new ArrayBuffer(bin.length));
    for (let i = 0; i < bin.length; i++) view.setUint8(i, bin.charCodeAt(i));
    const out = new Kind(bin.length >> 2);
    for (let i = 0; i < out.length; i++) out[i] = get.call(view, 4 * i, true);
    return out;
  }
  const float32 = (b) => typed(b, Float32Array, DataView.prototype.getFloat32);
  const uint32 = (b) => typed(b, Uint32Array, DataView.prototype.getUint32);
  const poses = int16(data.poses);
  const ghostPoses = data.ghost ? int16(data.ghost) : null;
  const keypoints = int16(data.keypoints);
  const referenceKeypoints = int16(data.reference_keypoints);
  const step = data.step;
  const Q = 1 / 32767;
  if (poses.length !== frames * nLinks * 7) throw new Error('episode data: poses truncated');

  // ---- page layout ----------------------------------------------------------------------
  const body = document.body;
  body.insertAdjacentHTML('beforeend', `
    <header><h1></h1><span class="note" id="note"></span></header>
    <div id="viewport"><div id="legend"></div><div id="caption"><span></span></div></div>
    <div id="controls">
      <button id="play" title="play / pause (space)">play</button>
      <button id="back" title="previous tick (←)">◀</button>
      <button id="forward" title="next tick (→)">▶</button>
      <input id="timeline" type="range" min="0" step="1">
      <span id="clock"></span>
      <label>speed <select id="speed"></select></label>
      <label>camera <select id="view">
        <option value="front">front</option><option value="side">side</option>
        <option value="signer">signer's view</option><option value="hand">hand close-up</option>
      </select></label>
      <label><input type="checkbox" id="ghost"> reference ghost</label>
      <label><input type="checkbox" id="rings" checked> keypoints</label>
    </div>
    <canvas id="plots"></canvas>`);
  body.querySelector('header h1').textContent = data.title;
  const notes = [`${data.name}, ${frames} ticks`];
  if (data.skipped_meshes > 0) {
    notes.push(`${data.skipped_meshes} mesh shapes not drawn: ${data.meshes_left_out.join('; ')}`);
  }
  document.getElementById('note').textContent = notes.join(' · ');
  const legend = document.getElementById('legend');
  legend.innerHTML = nKeypoints > 0
    ? '<span class="swatch" style="background:#ff7f0e"></span>robot keypoints' +
      '<span class="swatch" style="border:2px solid #2ca02c;width:7px;height:7px"></span>reference keypoints' +
      (ghostPoses ? '<span class="swatch" style="background:#6fbf73;opacity:.5"></span>reference pose (ghost)' : '') +
      (data.human ? '<span class="swatch" style="background:#7b3fa0"></span>human signer' : '')
    : (ghostPoses ? '<span class="swatch" style="background:#6fbf73;opacity:.5"></span>reference pose (ghost)' : '');

  // ---- scene: z-up data under one group turned to three.js's y-up ------------------------
  const viewport = document.getElementById('viewport');
  const renderer = new THREE.WebGLRenderer({ antialias: !flat, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  viewport.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  // The one frame conversion of the page: SDK world (z up, x forward) -> three.js (y up).
  const world = new THREE.Group();
  world.rotation.x = -Math.PI / 2;
  scene.add(world);
  world.updateMatrixWorld();
  // A z-up point (camera eyes and targets) in three.js's frame, through that same group.
  const toThree = (p) => world.localToWorld(new THREE.Vector3(p[0], p[1], p[2]));

  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f96, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(3, 6, 4);
  scene.add(sun);

  const lo = data.bounds.lo, hi = data.bounds.hi;
  const centre = [0, 1, 2].map((i) => 0.5 * (lo[i] + hi[i]));
  const extent = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 0.05);
  if (data.floating) {
    const size = Math.max(2, Math.ceil(2 * extent));
    const grid = new THREE.GridHelper(size, size * 4, 0xb0b6be, 0xd6dade);
    // GridHelper lies in its xz plane: turned into the z-up ground (z = 0).
    grid.rotation.x = Math.PI / 2;
    grid.position.set(centre[0], centre[1], 0);
    world.add(grid);
  }

  function geometryOf(g) {
    switch (g.kind) {
      case 'box': return new THREE.BoxGeometry(g.size[0], g.size[1], g.size[2]);
      // three.js builds cylinders and capsules along y; URDF's are along z.
      case 'cylinder': return new THREE.CylinderGeometry(g.radius, g.radius, g.length, 24).rotateX(Math.PI / 2);
      case 'capsule': return new THREE.CapsuleGeometry(g.radius, g.length, 6, 16).rotateX(Math.PI / 2);
      case 'sphere': return new THREE.SphereGeometry(g.radius, 20, 14);
      case 'mesh': {
        const m = data.meshes[g.mesh];
        if (!m) return null;
        const geometry = new THREE.BufferGeometry();
        geometry.setAttribute('position', new THREE.BufferAttribute(float32(m.positions_f32), 3));
        geometry.setIndex(new THREE.BufferAttribute(uint32(m.indices_u32), 1));
        geometry.scale(g.scale[0], g.scale[1], g.scale[2]);
        geometry.computeVertexNormals();
        return geometry;
      }
      default: return null;
    }
  }
  function buildRobot(materialOf) {
    return data.links.map((link) => {
      const group = new THREE.Group();
      const material = materialOf(link);
      for (const s of link.shapes) {
        const geometry = geometryOf(s.geometry);
        if (!geometry) continue;
        const mesh = new THREE.Mesh(geometry, material);
        mesh.position.set(s.origin[0], s.origin[1], s.origin[2]);
        const q = s.quat_xyzw;
        mesh.quaternion.set(q[0], q[1], q[2], q[3]);
        group.add(mesh);
      }
      world.add(group);
      return group;
    });
  }
  const robot = buildRobot((link) => flat
    ? new THREE.MeshBasicMaterial({ color: link.colour })
    : new THREE.MeshStandardMaterial({ color: link.colour, roughness: 0.6, metalness: 0.1 }));
  const ghostMaterial = new THREE.MeshBasicMaterial({
    color: 0x6fbf73, transparent: true, opacity: 0.28, depthWrite: false,
  });
  const ghost = ghostPoses ? buildRobot(() => ghostMaterial) : [];

  // Keypoints: robot dots and reference rings, a fixed size on screen.
  function spriteTexture(ring) {
    const c = document.createElement('canvas');
    c.width = c.height = 64;
    const g = c.getContext('2d');
    g.beginPath();
    g.arc(32, 32, ring ? 24 : 26, 0, 2 * Math.PI);
    if (ring) { g.lineWidth = 9; g.strokeStyle = '#2ca02c'; g.stroke(); }
    else { g.fillStyle = '#ff7f0e'; g.fill(); }
    return new THREE.CanvasTexture(c);
  }
  function pointCloud(ring) {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * nKeypoints), 3));
    const material = new THREE.PointsMaterial({
      size: ring ? 16 : 9, sizeAttenuation: false, map: spriteTexture(ring),
      transparent: true, alphaTest: 0.3, depthTest: false,
    });
    const points = new THREE.Points(geometry, material);
    points.renderOrder = ring ? 3 : 2;
    points.frustumCulled = false;
    world.add(points);
    return points;
  }
  const robotDots = nKeypoints > 0 ? pointCloud(false) : null;
  const referenceRings = nKeypoints > 0 ? pointCloud(true) : null;

  // The human signer beside the robot (a keypoint or SMPL-X input): joints and bones.
  const human = data.human ? (() => {
    const source = int16(data.human.points);
    const n = data.human.count;
    if (source.length !== frames * n * 3) throw new Error('episode data: human keypoints truncated');
    const positions = new Float32Array(3 * n);
    const joints = new THREE.BufferGeometry();
    joints.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    const dots = new THREE.Points(joints, new THREE.PointsMaterial({ color: 0x7b3fa0, size: 6, sizeAttenuation: false }));
    const index = new Uint32Array(data.human.bones.flat());
    const lines = new THREE.BufferGeometry();
    lines.setAttribute('position', joints.attributes.position);
    lines.setIndex(new THREE.BufferAttribute(index, 1));
    const bones = new THREE.LineSegments(lines, new THREE.LineBasicMaterial({ color: 0x7b3fa0 }));
    dots.frustumCulled = bones.frustumCulled = false;
    world.add(dots);
    world.add(bones);
    return { source, n, positions, attribute: joints.attributes.position, dots, bones };
  })() : null;
  // An absent hand (-32768) folds onto its wrist: nothing drawn, and no NaN for three.js.
  const WRIST = [5, 6];
  function placeHuman(f) {
    if (!human) return;
    const o = 3 * human.n * f;
    for (let p = 0; p < human.n; p++) {
      let src = o + 3 * p;
      if (human.source[src] === -32768) {
        const hand = p >= 9 + 21 ? 1 : 0;
        src = o + 3 * WRIST[hand];
      }
      for (let c = 0; c < 3; c++) human.positions[3 * p + c] = human.source[src + c] * step;
    }
    human.attribute.needsUpdate = true;
  }

  // ---- posing ---------------------------------------------------------------------------
  let frame = 0;
  function place(groups, source, f) {
    for (let l = 0; l < groups.length; l++) {
      const o = 7 * (f * nLinks + l);
      groups[l].position.set(source[o] * step, source[o + 1] * step, source[o + 2] * step);
      groups[l].quaternion.set(source[o + 3] * Q, source[o + 4] * Q, source[o + 5] * Q, source[o + 6] * Q).normalize();
    }
  }
  function placePoints(points, source, f) {
    if (!points) return;
    const a = points.geometry.attributes.position;
    for (let i = 0; i < 3 * nKeypoints; i++) a.array[i] = source[3 * nKeypoints * f + i] * step;
    a.needsUpdate = true;
  }
  function setFrame(f) {
    frame = Math.max(0, Math.min(frames - 1, f));
    place(robot, poses, frame);
    if (ghostPoses) place(ghost, ghostPoses, frame);
    placePoints(robotDots, keypoints, frame);
    placePoints(referenceRings, referenceKeypoints, frame);
    placeHuman(frame);
    timeline.value = String(frame);
    updateCaption();
    drawPlots();
  }
  // The stored tick shown at episode time t: the last at or before t.
  function frameAt(t) {
    let a = 0, b = frames - 1;
    if (t <= data.times[0]) return 0;
    while (a < b) {
      const m = (a + b + 1) >> 1;
      if (data.times[m] <= t + 1e-9) a = m; else b = m - 1;
    }
    return a;
  }

  // ---- camera ---------------------------------------------------------------------------
  const camera = new THREE.PerspectiveCamera(35, 1, Math.max(0.002, extent / 500), extent * 50);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  const fit = (size) => 1.25 * size / (2 * Math.tan((camera.fov * Math.PI / 180) / 2));
  function handCentre() {
    // The mean of the hand links' origins at the current tick: the right hand's when the robot
    // has one, else the left's (or a hand without a side).
    const hasRight = data.links.some((l) => l.hand && l.side === 'right');
    const use = [];
    for (let l = 0; l < nLinks; l++) {
      const link = data.links[l];
      if (!link.hand || (hasRight && link.side !== 'right')) continue;
      const o = 7 * (frame * nLinks + l);
      use.push([poses[o] * step, poses[o + 1] * step, poses[o + 2] * step]);
    }
    if (use.length === 0) return null;
    const c = [0, 1, 2].map((i) => use.reduce((s, p) => s + p[i], 0) / use.length);
    const r = Math.max(0.03, ...use.map((p) => Math.hypot(p[0] - c[0], p[1] - c[1], p[2] - c[2])));
    return { c, r };
  }
  function setView(name) {
    let target = centre, eye;
    const d = fit(extent);
    if (name === 'side') {
      eye = [centre[0], centre[1] - d, centre[2]];
    } else if (name === 'signer') {
      // Where the deaf interlocutor stands: in front of the robot, eyes near its head height,
      // looking at its chest and hands.
      const h = hi[2] - lo[2];
      target = [centre[0], centre[1], lo[2] + 0.72 * h];
      eye = [hi[0] + Math.max(0.6, 0.9 * extent), centre[1], lo[2] + 0.92 * h];
    } else if (name === 'hand') {
      const hand = handCentre();
      if (hand) {
        target = hand.c;
        const dist = fit(1.3 * hand.r);
        const dir = [0.8, -0.45, 0.4];
        const n = Math.hypot(...dir);
        eye = [0, 1, 2].map((i) => hand.c[i] + dist * dir[i] / n);
      } else {
        eye = [centre[0] + d, centre[1], centre[2]];
      }
    } else {
      name = 'front';
      eye = [centre[0] + d, centre[1], centre[2]];
    }
    viewSelect.value = name;
    camera.position.copy(toThree(eye));
    controls.target.copy(toThree(target));
    controls.update();
  }

  // ---- controls -------------------------------------------------------------------------
  const timeline = document.getElementById('timeline');
  timeline.max = String(frames - 1);
  const playButton = document.getElementById('play');
  const speedSelect = document.getElementById('speed');
  for (const s of [0.1, 0.25, 0.5, 1, 1.5, 2]) {
    const o = document.createElement('option');
    o.value = String(s);
    o.textContent = s + '×';
    speedSelect.appendChild(o);
  }
  const speedParam = Number(params.get('speed'));
  speedSelect.value = [0.1, 0.25, 0.5, 1, 1.5, 2].includes(speedParam) ? String(speedParam) : '1';
  const viewSelect = document.getElementById('view');
  const ghostBox = document.getElementById('ghost');
  const ringsBox = document.getElementById('rings');
  ghostBox.disabled = !ghostPoses;
  ghostBox.checked = !!ghostPoses && params.get('ghost') !== '0';
  if (nKeypoints === 0) ringsBox.disabled = true;

  let playing = false, clock = data.times[0], last = null;
  function setPlaying(p) {
    playing = p && frames > 1;
    playButton.textContent = playing ? 'pause' : 'play';
    last = null;
  }
  playButton.addEventListener('click', () => {
    if (!playing && frame === frames - 1) { clock = data.times[0]; setFrame(0); }
    setPlaying(!playing);
  });
  document.getElementById('back').addEventListener('click', () => { setPlaying(false); setFrame(frame - 1); clock = data.times[frame]; });
  document.getElementById('forward').addEventListener('click', () => { setPlaying(false); setFrame(frame + 1); clock = data.times[frame]; });
  timeline.addEventListener('input', () => { setFrame(Number(timeline.value)); clock = data.times[frame]; });
  viewSelect.addEventListener('change', () => setView(viewSelect.value));
  ghostBox.addEventListener('change', () => ghost.forEach((g) => { g.visible = ghostBox.checked; }));
  ringsBox.addEventListener('change', () => {
    if (robotDots) robotDots.visible = referenceRings.visible = ringsBox.checked;
  });
  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement && e.target.type !== 'range' && e.target.type !== 'checkbox') return;
    if (e.key === ' ') { e.preventDefault(); playButton.click(); }
    else if (e.key === 'ArrowLeft') { e.preventDefault(); document.getElementById('back').click(); }
    else if (e.key === 'ArrowRight') { e.preventDefault(); document.getElementById('forward').click(); }
  });

  // ---- caption --------------------------------------------------------------------------
  const caption = document.querySelector('#caption span');
  const clockText = document.getElementById('clock');
  function updateCaption() {
    const t = data.times[frame];
    const end = data.times[frames - 1];
    clockText.textContent = `${t.toFixed(2)} s / ${end.toFixed(2)} s`;
    const parts = [];
    if (data.text) parts.push(`“${data.text}”`);
    const g = data.glosses.find((s) => s.start <= t && t < s.end);
    if (g) parts.push(g.gloss);
    caption.textContent = parts.join('  ·  ');
    caption.style.display = parts.length ? '' : 'none';
  }

  // ---- plots: one strip per panel, a cursor at the shown tick ------------------------------
  const plotCanvas = document.getElementById('plots');
  const plotContext = plotCanvas.getContext('2d');
  const STRIP = 150;
  function drawPlots() {
    const ratio = window.devicePixelRatio || 1;
    const width = plotCanvas.clientWidth || document.documentElement.clientWidth;
    const height = STRIP * data.plots.length;
    if (plotCanvas.width !== Math.round(width * ratio) || plotCanvas.height !== Math.round(height * ratio)) {
      plotCanvas.width = Math.round(width * ratio);
      plotCanvas.height = Math.round(height * ratio);
      plotCanvas.style.height = height + 'px';
    }
    const g = plotContext;
    g.setTransform(ratio, 0, 0, ratio, 0, 0);
    g.clearRect(0, 0, width, height);
    const t0 = data.times[0], t1 = Math.max(data.times[frames - 1], t0 + 1e-6);
    const left = 64, right = width - 16;
    const x = (t) => left + (right - left) * (t - t0) / (t1 - t0);
    data.plots.forEach((panel, p) => {
      const top = p * STRIP + 22, bottom = (p + 1) * STRIP - 24;
      g.fillStyle = '#1d232a';
      g.font = '12px system-ui, sans-serif';
      g.fillText(panel.title, left, top - 8);
      g.strokeStyle = '#c8cdd3';
      g.strokeRect(left, top, right - left, bottom - top);
      let ymin = Infinity, ymax = -Infinity;
      for (const s of panel.series) for (const v of s.values) if (v !== null) { ymin = Math.min(ymin, v); ymax = Math.max(ymax, v); }
      if (!(ymin <= ymax)) {
        g.fillStyle = '#7a828c';
        g.fillText(panel.empty || 'no data', left + 10, (top + bottom) / 2);
        return;
      }
      if (ymin > 0) ymin = 0;
      if (ymax - ymin < 1e-9) ymax = ymin + 1;
      const y = (v) => bottom - (bottom - top) * (v - ymin) / (ymax - ymin);
      g.fillStyle = '#5a6470';
      g.textAlign = 'right';
      g.fillText(ymax.toPrecision(3), left - 6, top + 10);
      g.fillText(ymin.toPrecision(3), left - 6, bottom);
      g.textAlign = 'left';
      let lx = left + 8;
      for (const s of panel.series) {
        g.strokeStyle = s.colour;
        g.lineWidth = 1.5;
        g.beginPath();
        let pen = false;
        s.values.forEach((v, i) => {
          if (v === null) { pen = false; return; }
          if (pen) g.lineTo(x(data.times[i]), y(v)); else g.moveTo(x(data.times[i]), y(v));
          pen = true;
        });
        g.stroke();
        g.fillStyle = s.colour;
        g.fillRect(lx, bottom + 8, 10, 3);
        g.fillStyle = '#1d232a';
        const label = s.label + (s.values[frame] !== null ? ` ${s.values[frame].toPrecision(3)}` : '');
        g.fillText(label, lx + 14, bottom + 14);
        lx += g.measureText(label).width + 34;
      }
      g.strokeStyle = '#d62728';
      g.lineWidth = 1;
      g.beginPath();
      g.moveTo(x(data.times[frame]), top);
      g.lineTo(x(data.times[frame]), bottom);
      g.stroke();
    });
    g.fillStyle = '#5a6470';
    g.fillText('time [s]', right - 50, height - 4);
  }
  plotCanvas.addEventListener('click', (e) => {
    const rect = plotCanvas.getBoundingClientRect();
    const t0 = data.times[0], t1 = data.times[frames - 1];
    const t = t0 + (t1 - t0) * (e.clientX - rect.left - 64) / (rect.width - 80);
    setPlaying(false);
    setFrame(frameAt(t));
    clock = data.times[frame];
  });

  // ---- size, loop -----------------------------------------------------------------------
  function resize() {
    const w = viewport.clientWidth, h = viewport.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    drawPlots();
  }
  window.addEventListener('resize', resize);

  function loop(now) {
    if (playing) {
      if (last !== null) {
        clock += ((now - last) / 1000) * Number(speedSelect.value);
        if (clock >= data.times[frames - 1]) { clock = data.times[frames - 1]; setPlaying(false); }
        const f = frameAt(clock);
        if (f !== frame) setFrame(f);
      }
      last = now;
    }
    renderer.render(scene, camera);
    requestAnimationFrame(loop);
  }

  resize();
  const t = Number(params.get('t'));
  setFrame(params.has('t') && Number.isFinite(t) ? frameAt(t) : 0);
  clock = data.times[frame];
  setView(params.get('view') || 'front');
  ghost.forEach((g) => { g.visible = ghostBox.checked; });
  if (params.get('rings') === '0' && robotDots) {
    ringsBox.checked = false;
    robotDots.visible = referenceRings.visible = false;
  }
  renderer.render(scene, camera);
  // Plays on opening unless the fragment picks a time or says play=0.
  setPlaying(params.has('play') ? params.get('play') === '1' : !params.has('t'));
  body.dataset.frame = String(frame);
  // Milliseconds from navigation start to the first frame drawn.
  body.dataset.readyMs = String(Math.round(performance.now()));
  if (body.dataset.status !== 'error') body.dataset.status = 'ready';
  requestAnimationFrame(loop);
})();
