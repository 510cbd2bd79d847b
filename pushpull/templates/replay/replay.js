// The pushpull replay page: draws one recorded run on a canvas and plays it back.
// Everything it needs is in the page: the data block #replay-data and this script.
//
// Names (roles, states, regions, labels, the title) are data: they reach the page only as
// text (textContent, text nodes, dataset) or canvas text, never as HTML, a selector or code;
// objects keyed by them are read through `own` (a name may be "__proto__" or "constructor").
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("replay-data").textContent);
  const own = (obj, key) =>
    obj && Object.prototype.hasOwnProperty.call(obj, key) ? obj[key] : undefined;
  const n = data.n_agents;
  const frames = data.steps.length;
  const [xmin, ymin, xmax, ymax] = data.world.bounds;
  const world = data.world;

  const $ = (id) => document.getElementById(id);
  const canvas = $("arena");
  const ctx = canvas.getContext("2d");
  const tip = $("tip");
  const playButton = $("play");
  const scrub = $("scrub");
  const stepOut = $("step");
  const speedSelect = $("speed");
  const trailsBox = $("trails");
  const agentSelect = $("agent");
  const selectedText = $("selected-text");
  const fsaList = $("fsa");
  const fsaNote = $("fsa-note");
  const panels = $("panels");
  const vecView = $("vecview");
  const bars = $("bars").tBodies[0];
  const vecNote = $("vec-note");
  const timeline = $("timeline");
  const tlTip = $("tltip");
  const vectors = data.vectors;
  const fsaViews = new Map();
  for (const el of document.querySelectorAll(".fsa-svg")) fsaViews.set(el.dataset.role, el);

  const PAD = 12;
  let scale = 1;
  let cssWidth = 0;
  let stageWidth = 0;
  let cssHeight = 0;
  let frame = 0;
  let playing = false;
  let clockStep = 0; // the step the playback clock is at (fractional)
  let lastTime = null;
  let selected = -1;
  let hovered = -1;
  let arenaArrows = []; // the arrows drawn on the arena for the selected robot, for scripts

  const stateName = (k, i) => world.states[data.roles[i]][data.state[k * n + i]];
  const colorOf = (k, i) => data.colors[data.roles[i]][stateName(k, i)];
  const markerOf = (i) => own(data.markers, data.roles[i]) || "o";
  const xAt = (k, i) => data.pos[(k * n + i) * 2] / 100;
  const yAt = (k, i) => data.pos[(k * n + i) * 2 + 1] / 100;
  const cx = (x) => PAD + (x - xmin) * scale;
  const cy = (y) => PAD + (ymax - y) * scale;

  // Each agent's stretches in one state, as [first frame, last frame, colour], for the trails.
  const runs = [];
  for (let i = 0; i < n; i++) {
    const mine = [];
    let start = 0;
    for (let k = 1; k <= frames; k++) {
      if (k === frames || data.state[k * n + i] !== data.state[start * n + i]) {
        mine.push([start, Math.min(k, frames - 1), colorOf(start, i)]);
        start = k;
      }
    }
    runs.push(mine);
  }

  // Trails are drawn role by role, the most numerous role first (underneath), so that the
  // marks following a shill do not bury the shill's trail.
  const trailOrder = Object.values(world.roles)
    .filter(([a, b]) => b > a)
    .sort((p, q) => q[1] - q[0] - (p[1] - p[0]) || p[0] - q[0])
    .flatMap(([a, b]) => Array.from({ length: b - a }, (_, k) => a + k));

  // Each recorded robot's vectors: frame k's terms start at offsets[i][k] in values[i].
  const vecOffsets = {};
  const vecScale = {};
  if (vectors) {
    for (const a of vectors.agents) {
      const offs = new Int32Array(frames + 1);
      let big = [];
      for (let k = 0; k < frames; k++) {
        offs[k + 1] = offs[k] + 2 * termsAt(k, a).length;
      }
      vecOffsets[a] = offs;
      // A scale per robot, the same at every frame: its typical largest vector fills the view.
      const vals = vectors.values[a];
      for (let j = 0; j + 1 < vals.length; j += 2) big.push(Math.hypot(vals[j], vals[j + 1]));
      const tot = vectors.total[a];
      for (let j = 0; j + 1 < tot.length; j += 2) big.push(Math.hypot(tot[j], tot[j + 1]));
      big = big.filter((m) => m > 0).sort((p, q) => p - q);
      const typical = big.length ? big[Math.floor(0.95 * (big.length - 1))] / vectors.unit : 1;
      vecScale[a] = Math.max(typical, 0.05);
    }
  }

  function termsAt(k, i) {
    const role = data.roles[i];
    const asm = own(own(vectors.assemblages, role), stateName(k, i));
    return own(own(vectors.terms, role), asm) || [];
  }

  // The selected robot's terms at frame k: label, colour, x, y, magnitude and share of the
  // summed magnitudes; null when its vectors were not recorded.
  function vectorsAt(k, i) {
    if (!vectors || !(i in vecOffsets)) return null;
    const terms = termsAt(k, i);
    const vals = vectors.values[i];
    const o = vecOffsets[i][k];
    const out = terms.map(([label, color], j) => {
      const x = vals[o + 2 * j] / vectors.unit;
      const y = vals[o + 2 * j + 1] / vectors.unit;
      return { label, color, x, y, magnitude: Math.hypot(x, y) };
    });
    const whole = out.reduce((s, t) => s + t.magnitude, 0);
    for (const t of out) t.share = whole > 0 ? t.magnitude / whole : 0;
    const sx = vectors.total[i][2 * k] / vectors.unit;
    const sy = vectors.total[i][2 * k + 1] / vectors.unit;
    const moved = k + 1 < frames ? Math.hypot(xAt(k + 1, i) - xAt(k, i), yAt(k + 1, i) - yAt(k, i)) : 0;
    return {
      assemblage: own(own(vectors.assemblages, data.roles[i]), stateName(k, i)),
      terms: out,
      sum: { label: "sum", color: vectors.sum_color, x: sx, y: sy, magnitude: Math.hypot(sx, sy) },
      moved: data.steps[k + 1] === data.steps[k] + 1 ? moved : null,
    };
  }

  function robotRadius() {
    return Math.max(3.5, Math.min(8, scale * 1.6));
  }

  // The arena takes the stage's whole width at its own aspect; only an arena taller than wide
  // is held to 85% of the window's height, so that the controls stay in view.
  function resize() {
    stageWidth = canvas.parentElement.clientWidth;
    const tallest = Math.max(window.innerHeight * 0.85, 200);
    scale = Math.min(
      Math.max(stageWidth - 2 * PAD, 1) / (xmax - xmin),
      (tallest - 2 * PAD) / (ymax - ymin),
    );
    cssWidth = Math.round((xmax - xmin) * scale + 2 * PAD);
    cssHeight = Math.round((ymax - ymin) * scale + 2 * PAD);
    canvas.style.width = cssWidth + "px";
    canvas.style.margin = "0 auto";
    const dpr = window.devicePixelRatio || 1;
    canvas.width = Math.round(cssWidth * dpr);
    canvas.height = Math.round(cssHeight * dpr);
    canvas.style.height = cssHeight + "px";
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    draw();
  }

  function shape(c, marker, x, y, r) {
    c.beginPath();
    if (marker === "s") {
      c.rect(x - r * 0.88, y - r * 0.88, r * 1.76, r * 1.76);
    } else if (marker === "D") {
      c.moveTo(x, y - r * 1.15);
      c.lineTo(x + r * 1.15, y);
      c.lineTo(x, y + r * 1.15);
      c.lineTo(x - r * 1.15, y);
      c.closePath();
    } else if (marker === "^" || marker === "v") {
      const d = marker === "^" ? 1 : -1;
      c.moveTo(x, y - d * r * 1.2);
      c.lineTo(x + r * 1.05, y + d * r * 0.75);
      c.lineTo(x - r * 1.05, y + d * r * 0.75);
      c.closePath();
    } else {
      c.arc(x, y, r, 0, 2 * Math.PI);
    }
  }

  // Robot i's marker, in its colour at this frame, outlined.
  function mark(c, i, x, y, r, outline, width) {
    shape(c, markerOf(i), x, y, r);
    c.fillStyle = colorOf(frame, i);
    c.fill();
    c.strokeStyle = outline;
    c.lineWidth = width;
    c.stroke();
  }

  function drawArena() {
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, cssWidth, cssHeight);
    ctx.fillStyle = "#fbfbf8";
    ctx.strokeStyle = "#999";
    ctx.lineWidth = 1;
    ctx.fillRect(cx(xmin), cy(ymax), (xmax - xmin) * scale, (ymax - ymin) * scale);
    ctx.strokeRect(cx(xmin), cy(ymax), (xmax - xmin) * scale, (ymax - ymin) * scale);
    ctx.font = "12px system-ui, sans-serif";
    ctx.textAlign = "center";
    for (const [name, reg] of Object.entries(world.regions)) {
      ctx.beginPath();
      ctx.arc(cx(reg.center[0]), cy(reg.center[1]), reg.radius * scale, 0, 2 * Math.PI);
      ctx.fillStyle = "#e8e8e8";
      ctx.fill();
      ctx.strokeStyle = "#8c8c8c";
      ctx.stroke();
      ctx.fillStyle = "#737373";
      ctx.textBaseline = "bottom";
      ctx.fillText(name, cx(reg.center[0]), cy(reg.center[1] + reg.radius) - 2);
    }
    for (const ob of world.obstacles) {
      ctx.beginPath();
      ctx.arc(cx(ob.center[0]), cy(ob.center[1]), ob.radius * scale, 0, 2 * Math.PI);
      ctx.fillStyle = "#595959";
      ctx.fill();
      ctx.strokeStyle = "#000";
      ctx.stroke();
    }
  }

  function drawTrails() {
    ctx.lineWidth = Math.max(1.5, Math.min(3, scale * 0.35));
    ctx.lineJoin = "round";
    ctx.lineCap = "round";
    ctx.globalAlpha = 0.85;
    for (const i of trailOrder) {
      for (const [a, b, color] of runs[i]) {
        if (a >= frame) break;
        ctx.beginPath();
        ctx.moveTo(cx(xAt(a, i)), cy(yAt(a, i)));
        for (let k = a + 1; k <= Math.min(b, frame); k++) ctx.lineTo(cx(xAt(k, i)), cy(yAt(k, i)));
        ctx.strokeStyle = color;
        ctx.stroke();
      }
    }
    ctx.globalAlpha = 1;
  }

  function drawRobots() {
    const r = robotRadius();
    for (let i = 0; i < n; i++) {
      const x = cx(xAt(frame, i));
      const y = cy(yAt(frame, i));
      if (i === selected || i === hovered) {
        ctx.beginPath();
        ctx.arc(x, y, r + 4, 0, 2 * Math.PI);
        ctx.strokeStyle = i === selected ? "#d62728" : "#555";
        ctx.lineWidth = 2;
        ctx.stroke();
      }
      mark(ctx, i, x, y, r, "#000", 0.8);
    }
  }

  function arrow(c, x0, y0, x1, y1, color, width) {
    const len = Math.hypot(x1 - x0, y1 - y0);
    if (len < 0.5) return;
    const ux = (x1 - x0) / len;
    const uy = (y1 - y0) / len;
    const head = Math.min(4 + 2.2 * width, len * 0.6);
    for (const [col, w] of [["rgba(255,255,255,0.9)", width + 3], [color, width]]) {
      c.strokeStyle = col;
      c.fillStyle = col;
      c.lineWidth = w;
      c.lineCap = "round";
      c.beginPath();
      c.moveTo(x0, y0);
      c.lineTo(x1 - ux * head * 0.8, y1 - uy * head * 0.8);
      c.stroke();
      c.beginPath();
      const grow = col === color ? 0 : 1.5;
      c.moveTo(x1 + ux * grow, y1 + uy * grow);
      c.lineTo(x1 - ux * head - uy * (head * 0.5 + grow), y1 - uy * head + ux * (head * 0.5 + grow));
      c.lineTo(x1 - ux * head + uy * (head * 0.5 + grow), y1 - uy * head - ux * (head * 0.5 + grow));
      c.closePath();
      c.fill();
    }
  }

  // The selected robot's term arrows and their sum on the arena: one unit of vector is as
  // long as the robot's typical largest vector, scaled to a legible 70 px at most.
  function drawArenaArrows() {
    arenaArrows = [];
    const v = selected >= 0 ? vectorsAt(frame, selected) : null;
    if (!v) return;
    const x = cx(xAt(frame, selected));
    const y = cy(yAt(frame, selected));
    const px = Math.max(28, Math.min(70, scale * 8)) / vecScale[selected];
    const cap = 1.6 * Math.max(28, Math.min(70, scale * 8));
    for (const t of [...v.terms, v.sum]) {
      if (t.magnitude === 0) continue;
      const len = Math.min(t.magnitude * px, cap);
      const x1 = x + (t.x / t.magnitude) * len;
      const y1 = y - (t.y / t.magnitude) * len;
      const width = t === v.sum ? 3 : 2.2;
      arrow(ctx, x, y, x1, y1, t.color, width);
      arenaArrows.push({ label: t.label, color: t.color, x0: x, y0: y, x1, y1, width });
    }
  }

  function draw() {
    drawArena();
    if (trailsBox.checked) drawTrails();
    drawRobots();
    drawArenaArrows();
    const step = data.steps[frame];
    stepOut.textContent = "step " + step + " / " + data.last_step;
    document.body.dataset.step = String(step);
    scrub.value = String(frame);
    showSelected();
    if (hovered >= 0) showTip(hovered);
  }

  // The selected robot: its state now and since when, its FSA with that state lit and the
  // transition that brought it there marked, its vectors, and its state over the whole run.
  function showSelected() {
    agentSelect.value = String(selected);
    if (selected < 0) {
      selectedText.textContent = "No robot selected: click one, or pick it from the list.";
      panels.hidden = true;
      timeline.hidden = true;
      tlTip.hidden = true;
      return;
    }
    const role = data.roles[selected];
    const now = stateName(frame, selected);
    let since = frame;
    while (since > 0 && stateName(since - 1, selected) === now) since--;
    selectedText.textContent =
      "Robot " + selected + " (" + role + "): " + now + ", since step " + data.steps[since] + ".";
    panels.hidden = false;
    showFsa(role, now, since);
    showVectors();
    timeline.hidden = false;
    drawTimeline();
  }

  // A state's or an edge's group in the role's diagram, by its id (not by a selector: a name
  // may hold any character).
  function stateGroup(role, kind, name) {
    const view = fsaViews.get(role);
    const el = view ? document.getElementById("fsa-" + role + "-" + kind + ":" + name) : null;
    return el && view.contains(el) ? el : null;
  }

  function showFsa(role, now, since) {
    for (const [r, el] of fsaViews) el.hidden = r !== role;
    const view = fsaViews.get(role);
    fsaList.hidden = Boolean(view);
    if (view) {
      for (const el of view.querySelectorAll(".lit, .fired, .fired-head")) {
        el.classList.remove("lit", "fired", "fired-head");
      }
      for (const suffix of ["", ":inner"]) stateGroup(role, "state", now + suffix)?.classList.add("lit");
      // The transition that fired last: into this state at `since`, or the initial arrow.
      // (A robot can leave its initial state at step 0 itself: frame 0 shows the state after.)
      const first = own(data.initial, role);
      const before =
        since > 0 ? stateName(since - 1, selected) : first && first !== now ? first : null;
      const key = before === null ? "initial::" + now : "transition:" + before + ":" + now;
      const [kind, ...rest] = key.split(":");
      const edge = stateGroup(role, kind, rest.join(":"));
      const head = stateGroup(role, kind, rest.join(":") + ":head");
      edge?.classList.add("fired");
      head?.classList.add("fired-head");
      fsaNote.textContent =
        before === null
          ? now + " since the start (the initial state)."
          : "Last transition: " + before + " \u2192 " + now + " at step " + data.steps[since] + ".";
    } else {
      fsaNote.textContent = "";
    }
    fsaList.replaceChildren(
      ...world.states[role].map((s) => {
        const li = document.createElement("li");
        const dot = document.createElement("i");
        dot.style.background = data.colors[role][s];
        li.append(dot, s);
        li.dataset.state = s;
        if (s === now) li.className = "current";
        return li;
      }),
    );
  }

  // Jump to the next frame at which the selected robot enters `state` (searching on from the
  // start when it does not enter it again); false when it never does.
  function enter(state) {
    if (selected < 0) return false;
    const entered = (k) =>
      stateName(k, selected) === state && (k === 0 || stateName(k - 1, selected) !== state);
    for (let d = 1; d <= frames; d++) {
      const k = (frame + d) % frames;
      if (entered(k)) {
        setFrame(k);
        return true;
      }
    }
    fsaNote.textContent = "Robot " + selected + " never enters " + state + " in this run.";
    return false;
  }

  function showVectors() {
    const v = vectorsAt(frame, selected);
    const c = vecView.getContext("2d");
    const size = Math.max(vecView.clientWidth, 120);
    const dpr = window.devicePixelRatio || 1;
    vecView.width = Math.round(size * dpr);
    vecView.height = Math.round(size * dpr);
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    c.clearRect(0, 0, size, size);
    c.fillStyle = "#fbfbf8";
    c.fillRect(0, 0, size, size);
    if (!v) {
      bars.replaceChildren();
      vecNote.textContent = vectors
        ? "Robot " + selected + "'s vectors are not in this page" +
          (vectors.left_out
            ? ": " + vectors.left_out + " recorded robots were left out to keep the page small; choose robots with --vectors."
            : " (mission run --vectors chose others).")
        : "This run recorded no vectors: write it with mission run --out DIR or --animate (vectors are recorded by default).";
      c.fillStyle = "#777";
      c.font = "12px system-ui, sans-serif";
      c.textAlign = "center";
      c.fillText("no vectors recorded", size / 2, size / 2);
      return;
    }
    // The neighbourhood, 12 m around the robot: the robots it reacts to and any obstacle.
    const half = size / 2;
    const m = half / 12;
    const ox = xAt(frame, selected);
    const oy = yAt(frame, selected);
    const vx = (x) => half + (x - ox) * m;
    const vy = (y) => half - (y - oy) * m;
    for (const ob of world.obstacles) {
      c.beginPath();
      c.arc(vx(ob.center[0]), vy(ob.center[1]), ob.radius * m, 0, 2 * Math.PI);
      c.fillStyle = "#595959";
      c.fill();
    }
    for (let i = 0; i < n; i++) {
      if (i === selected) continue;
      const x = vx(xAt(frame, i));
      const y = vy(yAt(frame, i));
      if (x < -10 || y < -10 || x > size + 10 || y > size + 10) continue;
      mark(c, i, x, y, 5, "#000", 0.8);
    }
    mark(c, selected, half, half, 6, "#d62728", 2);
    // Arrows: the robot's typical largest vector is 70% of the way to the edge.
    const px = (0.7 * half) / vecScale[selected];
    c.font = "12px system-ui, sans-serif";
    c.textBaseline = "middle";
    for (const t of [...v.terms, v.sum]) {
      if (t.magnitude === 0) continue;
      const len = Math.min(t.magnitude * px, half - 6);
      const ux = t.x / t.magnitude;
      const uy = t.y / t.magnitude;
      arrow(c, half, half, half + ux * len, half - uy * len, t.color, t === v.sum ? 3 : 2.2);
    }
    for (const t of [...v.terms, v.sum]) {
      if (t.magnitude === 0) continue;
      const len = Math.min(t.magnitude * px, half - 6);
      const ux = t.x / t.magnitude;
      const uy = t.y / t.magnitude;
      const wide = c.measureText(t.label).width;
      let lx = half + ux * (len + 6);
      const ly = Math.max(8, Math.min(size - 24, half - uy * (len + 6)));
      c.textAlign = "left";
      if (ux < 0) lx -= wide; // labels end at the tips of arrows that point left
      lx = Math.max(2, Math.min(size - 2 - wide, lx));
      c.lineWidth = 3;
      c.strokeStyle = "rgba(255,255,255,0.9)";
      c.strokeText(t.label, lx, ly);
      c.fillStyle = t === v.sum ? "#111" : t.color;
      c.fillText(t.label, lx, ly);
    }
    // Terms pulling with no force now (nobody in range, no obstacle) have no arrow: name them.
    const zero = v.terms.filter((t) => t.magnitude === 0).map((t) => t.label);
    if (zero.length) {
      c.textAlign = "left";
      c.textBaseline = "top";
      c.fillStyle = "#555";
      c.fillText("zero now: " + zero.join(", "), 6, 6);
    }
    // A scale bar: how long a vector of length 1 is drawn.
    const unitPx = Math.min(px, size - 20);
    c.strokeStyle = "#333";
    c.lineWidth = 1.5;
    c.beginPath();
    c.moveTo(8, size - 10);
    c.lineTo(8 + unitPx, size - 10);
    c.stroke();
    c.fillStyle = "#333";
    c.textAlign = "left";
    c.textBaseline = "bottom";
    c.fillText(unitPx >= px ? "1.0" : "1.0 (cut)", 10, size - 13);
    // The bars: magnitude and share of each term, largest bar full width.
    const top = Math.max(...v.terms.map((t) => t.magnitude), v.sum.magnitude, 1e-9);
    const rows = [...v.terms, v.sum].map((t) => {
      const tr = document.createElement("tr");
      tr.dataset.label = t.label;
      if (t === v.sum) tr.className = "sum";
      const name = document.createElement("td");
      const sw = document.createElement("i");
      sw.style.background = t.color;
      name.append(sw, t.label);
      const bar = document.createElement("td");
      bar.className = "bar";
      const fill = document.createElement("div");
      fill.style.width = ((100 * t.magnitude) / top).toFixed(1) + "%";
      fill.style.background = t.color;
      bar.append(fill);
      const mag = document.createElement("td");
      mag.className = "num";
      mag.textContent = t.magnitude.toFixed(3);
      const share = document.createElement("td");
      share.className = "num";
      share.textContent = t === v.sum ? "" : Math.round(100 * t.share) + "%";
      tr.append(name, bar, mag, share);
      return tr;
    });
    bars.replaceChildren(...rows);
    vecNote.textContent =
      v.assemblage +
      " sums " +
      v.terms.length +
      " terms; share = a term's magnitude over the terms' total." +
      (v.moved !== null ? " Moved " + v.moved.toFixed(3) + " m this step." : "");
  }

  // Each visit to a state is at least MIN_VISIT_PX wide, so that a 2-step visit shows.
  const MIN_VISIT_PX = 4;
  function visitBoxes() {
    const w = Math.max(timeline.clientWidth, 100);
    const per = w / frames;
    return runs[selected].map(([a, b, color]) => {
      const width = Math.max((b - a + (b === frames - 1 ? 1 : 0)) * per, MIN_VISIT_PX);
      // whole pixels, so that a visit at its minimum width is not blurred into its neighbours
      return { a, b, color, x: Math.round(Math.min(a * per, w - width)), width: Math.round(width) };
    });
  }

  function drawTimeline() {
    const w = Math.max(timeline.clientWidth, 100);
    const h = 30;
    const dpr = window.devicePixelRatio || 1;
    timeline.width = Math.round(w * dpr);
    timeline.height = Math.round(h * dpr);
    const t = timeline.getContext("2d");
    t.setTransform(dpr, 0, 0, dpr, 0, 0);
    t.clearRect(0, 0, w, h);
    const boxes = visitBoxes();
    // Long visits first, so that short ones (drawn at their minimum width) stay on top.
    for (const box of [...boxes].sort((p, q) => q.width - p.width)) {
      t.fillStyle = box.color;
      t.fillRect(box.x, 5, box.width, h - 10);
      if (box.width >= 8) {
        t.strokeStyle = "rgba(0,0,0,0.3)";
        t.lineWidth = 1;
        t.strokeRect(box.x + 0.5, 5.5, box.width - 1, h - 11);
      }
    }
    const per = w / frames;
    t.fillStyle = "#000";
    t.fillRect(Math.min(frame * per, w - 2), 0, 2, h);
  }

  // The visit under a point of the strip: the narrowest one there, since it is drawn on top.
  function visitAt(px) {
    const hits = visitBoxes().filter((b) => px >= b.x - 1 && px <= b.x + b.width + 1);
    return hits.sort((p, q) => p.width - q.width)[0] || null;
  }

  function showTip(i) {
    tip.textContent =
      "robot " + i + " \u00b7 " + data.roles[i] + " \u00b7 " + stateName(frame, i);
    const x = cx(xAt(frame, i));
    const y = cy(yAt(frame, i));
    tip.hidden = false;
    const left = Math.min(x + 12, cssWidth - tip.offsetWidth - 2);
    tip.style.left = Math.max(left, 0) + "px";
    tip.style.top = Math.max(y - tip.offsetHeight - 8, 0) + "px";
  }

  function agentAt(px, py) {
    let best = -1;
    let bestD = (robotRadius() + 6) ** 2;
    for (let i = 0; i < n; i++) {
      const d = (cx(xAt(frame, i)) - px) ** 2 + (cy(yAt(frame, i)) - py) ** 2;
      if (d <= bestD) {
        best = i;
        bestD = d;
      }
    }
    return best;
  }

  function setFrame(k) {
    frame = Math.max(0, Math.min(frames - 1, Math.round(k)));
    clockStep = data.steps[frame];
    draw();
  }

  function setPlaying(on) {
    playing = on && frames > 1;
    playButton.textContent = playing ? "\u275a\u275a pause" : "\u25b6 play";
    playButton.setAttribute("aria-pressed", String(playing));
    lastTime = null;
    if (playing) {
      if (frame >= frames - 1) setFrame(0);
      requestAnimationFrame(tick);
    }
  }

  function tick(time) {
    if (!playing) return;
    if (lastTime !== null) {
      clockStep += ((time - lastTime) / 1000) * Number(speedSelect.value);
      let k = frame;
      while (k + 1 < frames && data.steps[k + 1] <= clockStep) k++;
      if (k !== frame) {
        frame = k;
        draw();
      }
      if (frame >= frames - 1) {
        setPlaying(false);
        return;
      }
    }
    lastTime = time;
    requestAnimationFrame(tick);
  }

  function pointer(ev) {
    const box = canvas.getBoundingClientRect();
    return [ev.clientX - box.left, ev.clientY - box.top];
  }

  playButton.addEventListener("click", () => setPlaying(!playing));
  scrub.addEventListener("input", () => setFrame(Number(scrub.value)));
  trailsBox.addEventListener("change", draw);
  agentSelect.addEventListener("change", () => {
    selected = Number(agentSelect.value);
    draw();
  });
  canvas.addEventListener("mousemove", (ev) => {
    const i = agentAt(...pointer(ev));
    if (i !== hovered) {
      hovered = i;
      if (i < 0) tip.hidden = true;
      draw();
    }
  });
  canvas.addEventListener("mouseleave", () => {
    hovered = -1;
    tip.hidden = true;
    draw();
  });
  canvas.addEventListener("click", (ev) => {
    selected = agentAt(...pointer(ev));
    draw();
  });
  timeline.addEventListener("click", (ev) => {
    const box = timeline.getBoundingClientRect();
    const px = ev.clientX - box.left;
    const visit = visitAt(px);
    const k = Math.round((px / box.width) * frames - 0.5);
    // Inside a visit drawn wider than its steps, land on the visit itself.
    setFrame(visit && (k < visit.a || k > visit.b) ? visit.a : k);
  });
  timeline.addEventListener("mousemove", (ev) => {
    const box = timeline.getBoundingClientRect();
    const visit = visitAt(ev.clientX - box.left);
    if (!visit) {
      tlTip.hidden = true;
      return;
    }
    const first = data.steps[visit.a];
    const last = visit.b === frames - 1 ? data.steps[visit.b] : data.steps[visit.b] - 1;
    const steps = last - first + 1;
    tlTip.textContent =
      stateName(visit.a, selected) +
      " \u00b7 steps " + first + "\u2013" + last + " (" + steps + (steps === 1 ? " step" : " steps") + ")";
    tlTip.hidden = false;
    const host = timeline.parentElement.getBoundingClientRect();
    tlTip.style.left = Math.max(0, Math.min(ev.clientX - host.left + 10, host.width - tlTip.offsetWidth)) + "px";
    tlTip.style.top = box.top - host.top - tlTip.offsetHeight - 4 + "px";
  });
  timeline.addEventListener("mouseleave", () => {
    tlTip.hidden = true;
  });
  for (const role of fsaViews.keys()) {
    for (const s of world.states[role]) {
      for (const suffix of ["", ":inner", ":text"]) {
        stateGroup(role, "state", s + suffix)?.addEventListener("click", () => enter(s));
      }
    }
  }
  fsaList.addEventListener("click", (ev) => {
    const li = ev.target.closest("li");
    if (li) enter(li.dataset.state);
  });
  document.addEventListener("keydown", (ev) => {
    if (ev.target instanceof HTMLSelectElement) return;
    const jump = ev.shiftKey ? 10 : 1;
    if (ev.key === " ") setPlaying(!playing);
    else if (ev.key === "ArrowRight") setFrame(frame + jump);
    else if (ev.key === "ArrowLeft") setFrame(frame - jump);
    else if (ev.key === "Home") setFrame(0);
    else if (ev.key === "End") setFrame(frames - 1);
    else return;
    ev.preventDefault();
  });
  // Redraw at the new size whenever the stage's width changes (window, scrollbar, zoom).
  new ResizeObserver(() => {
    if (canvas.parentElement.clientWidth !== stageWidth) resize();
  }).observe(canvas.parentElement);
  window.addEventListener("resize", resize);

  // The legend: one swatch per role and state, in the robot's marker shape.
  const legend = $("legend");
  for (const [role, s] of data.legend) {
    const item = document.createElement("span");
    const sw = document.createElement("canvas");
    sw.width = 28;
    sw.height = 28;
    sw.style.width = "14px";
    sw.style.height = "14px";
    const c = sw.getContext("2d");
    c.scale(2, 2);
    shape(c, own(data.markers, role) || "o", 7, 7, 5);
    c.fillStyle = data.colors[role][s];
    c.fill();
    c.strokeStyle = "#000";
    c.lineWidth = 0.8;
    c.stroke();
    item.append(sw, role + " " + s);
    legend.append(item);
  }

  // A small interface for scripts (and tests) driving the page.
  window.replay = {
    get frame() {
      return frame;
    },
    get step() {
      return data.steps[frame];
    },
    get playing() {
      return playing;
    },
    frames,
    setFrame,
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    select(i) {
      selected = i;
      draw();
    },
    state: (i) => stateName(frame, i),
    // Robot i's vectors at this frame (terms with label, colour, x, y, magnitude, share; sum).
    vectors: (i) => vectorsAt(frame, i),
    // The arrows drawn on the arena for the selected robot, in CSS pixels.
    arrows: () => arenaArrows.map((a) => ({ ...a })),
    // The lit state and marked transition of the selected robot's FSA (ids in its SVG).
    fsaLit: () => {
      const view = selected >= 0 ? fsaViews.get(data.roles[selected]) : null;
      if (!view) return null;
      const prefix = "fsa-" + data.roles[selected] + "-";
      const strip = (el) => el.id.slice(prefix.length);
      return {
        states: [...view.querySelectorAll(".lit")].map(strip),
        transitions: [...view.querySelectorAll(".fired")].map(strip),
      };
    },
    enter,
    color: (i) => colorOf(frame, i),
    // Where robot i is drawn now, in CSS pixels from the canvas's top left corner.
    where: (i) => ({ x: cx(xAt(frame, i)), y: cy(yAt(frame, i)) }),
    // Where an arena point (in metres) is drawn, likewise.
    project: (x, y) => ({ x: cx(x), y: cy(y) }),
  };

  resize();
})();
