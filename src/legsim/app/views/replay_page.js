// legsim replay: draws the frames of the inlined run data with plotly.js (no network access).
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("replay-data").textContent);
  const scene = document.getElementById("view3d"), plots = document.getElementById("timeplots");
  const slider = document.getElementById("slider"), clock = document.getElementById("clock");
  const playButton = document.getElementById("play"), speedSelect = document.getElementById("speed");
  const followBox = document.getElementById("follow"), stability = document.getElementById("stability");
  const FOLLOW_HALF_M = D.follow_half_m, Z_LOW_M = -0.1, Z_HIGH_M = 0.7;
  const nFrames = D.frames.length, nFeet = D.legs.length, nJoints = D.joint_names.length;
  const zmpJudged = D.stability.point === "zmp";  // the indicator judges the ZMP (the biped), else the COM
  const judged = D.stability.point.toUpperCase();
  const replay = { ready: false, duration_s: D.duration_s, time_s: 0, frame: 0, setTime: setTime,
    frame_times_s: D.frame_t.map(function (t) { return t - D.t0_s; }) };
  window.legsimReplay = replay;
  slider.max = String(D.duration_s);
  slider.step = String(D.frame_dt_s);

  // the robot: every geom's local mesh in one mesh3d trace, moved per frame by its pose
  const faces = { i: [], j: [], k: [], color: [] };
  let offset = 0;
  D.geoms.forEach(function (g) {
    for (let f = 0; f < g.f.length; f += 3) {
      faces.i.push(g.f[f] + offset); faces.j.push(g.f[f + 1] + offset); faces.k.push(g.f[f + 2] + offset);
      faces.color.push(g.color);
    }
    offset += g.v.length / 3;
  });

  function robotVertices(frame) {
    const P = frame.pose, x = [], y = [], z = [];
    D.geoms.forEach(function (g, n) {
      const o = 12 * n, R = P.slice(o + 3, o + 12);
      for (let v = 0; v < g.v.length; v += 3) {
        const a = g.v[v], b = g.v[v + 1], c = g.v[v + 2];
        x.push(P[o] + R[0] * a + R[1] * b + R[2] * c);
        y.push(P[o + 1] + R[3] * a + R[4] * b + R[5] * c);
        z.push(P[o + 2] + R[6] * a + R[7] * b + R[8] * c);
      }
    });
    return [x, y, z];
  }

  // the ground: the sampled grid as a mesh (the robot's mesh shader serves both)
  const terrain = (function () {
    const T = D.terrain, nx = T.x.length, ny = T.y.length, g = { x: [], y: [], z: [], i: [], j: [], k: [] };
    for (let r = 0; r < ny; r++) {
      for (let c = 0; c < nx; c++) { g.x.push(T.x[c]); g.y.push(T.y[r]); g.z.push(T.z[r][c]); }
    }
    for (let r = 0; r + 1 < ny; r++) {
      for (let c = 0; c + 1 < nx; c++) {
        const a = r * nx + c;
        g.i.push(a, a); g.j.push(a + 1, a + nx + 1); g.k.push(a + nx + 1, a + nx);
      }
    }
    return { type: "mesh3d", x: g.x, y: g.y, z: g.z, i: g.i, j: g.j, k: g.k, color: "rgb(185,185,175)",
      flatshading: true, hoverinfo: "skip", name: "terrain", lighting: { ambient: 0.85, diffuse: 0.3 } };
  })();

  // five traces (fewer GL objects draw faster): terrain; one mesh for the robot and the support
  // polygon; force arrows; polygon outline; one marker trace for arrow tips, COM, ZMP and joints
  const POLYGON_COLOUR = "rgb(90,200,110)", RED = "rgb(220,40,30)", BLUE = "rgb(40,90,220)";
  function sceneTraces(frame) {
    const v = robotVertices(frame), mesh = { i: faces.i.slice(), j: faces.j.slice(), k: faces.k.slice(),
      color: faces.color.slice() };
    const poly = frame.polygon, px = [], py = [], pz = [], base = v[0].length;
    for (let n = 0; n < poly.length; n += 3) { px.push(poly[n]); py.push(poly[n + 1]); pz.push(poly[n + 2]); }
    for (let n = 1; n + 1 < px.length; n++) {
      mesh.i.push(base); mesh.j.push(base + n); mesh.k.push(base + n + 1); mesh.color.push(POLYGON_COLOUR);
    }
    const robot = {
      type: "mesh3d", x: v[0].concat(px), y: v[1].concat(py), z: v[2].concat(pz), i: mesh.i, j: mesh.j, k: mesh.k,
      facecolor: mesh.color, flatshading: true, hoverinfo: "skip", name: "robot and support polygon",
      lighting: { ambient: 0.55, diffuse: 0.8 },
    };
    const ax = [], ay = [], az = [];
    const marks = { x: [], y: [], z: [], color: [], size: [], symbol: [], text: [] };
    const mark = function (p, color, size, symbol, text) {
      marks.x.push(p[0]); marks.y.push(p[1]); marks.z.push(p[2]);
      marks.color.push(color); marks.size.push(size); marks.symbol.push(symbol); marks.text.push(text);
    };
    for (let l = 0; l < nFeet; l++) {
      const p = frame.feet.slice(3 * l, 3 * l + 3), F = frame.force.slice(3 * l, 3 * l + 3);
      const s = D.arrow_m_per_N, e = [p[0] + s * F[0], p[1] + s * F[1], p[2] + s * F[2]];
      const magnitude = Math.hypot(F[0], F[1], F[2]);
      if (magnitude < 1.0) continue;
      ax.push(p[0], e[0], null); ay.push(p[1], e[1], null); az.push(p[2], e[2], null);
      mark(e, RED, 7, "diamond", D.legs[l] + " foot force " + magnitude.toFixed(0) + " N");
    }
    const arrows = { type: "scatter3d", mode: "lines", x: ax, y: ay, z: az, line: { color: RED, width: 6 },
      hoverinfo: "skip", name: "foot forces" };
    const outline = { type: "scatter3d", mode: "lines", hoverinfo: "skip", name: "support outline",
      x: px.concat(px.slice(0, 1)), y: py.concat(py.slice(0, 1)), z: pz.concat(pz.slice(0, 1)),
      line: { color: "rgb(20,120,40)", width: 4 } };
    mark(frame.com, frame.stable || zmpJudged ? "black" : "rgb(200,0,0)", 11, "diamond", "COM ground projection");
    if (frame.zmp) mark(frame.zmp, frame.stable || !zmpJudged ? "magenta" : "rgb(200,0,0)", 9, "x", "ZMP");
    for (let n = 0; n < nJoints; n++) {
      const p = frame.power[n];
      mark(frame.joints.slice(3 * n, 3 * n + 3), p >= 0 ? RED : BLUE,
        6 + 10 * Math.min(1, Math.sqrt(Math.abs(p) / D.power_scale_W)), "circle", D.joint_names[n] + " " + p.toFixed(1) + " W");
    }
    const markers = { type: "scatter3d", mode: "markers", x: marks.x, y: marks.y, z: marks.z, text: marks.text,
      hoverinfo: "text", name: "markers", marker: { color: marks.color, size: marks.size, symbol: marks.symbol } };
    return [terrain, robot, arrows, outline, markers];
  }

  function sceneLayout(frame) {
    const layout = { margin: { l: 0, r: 0, t: 0, b: 0 }, showlegend: false, uirevision: "keep",
      scene: { uirevision: "keep", aspectmode: "manual", xaxis: { title: "x [m]" }, yaxis: { title: "y [m]" },
        zaxis: { title: "z [m]" }, camera: { eye: { x: 0.55, y: -1.05, z: 0.45 } } } };
    const s = layout.scene, tx = D.terrain.x, ty = D.terrain.y;
    let xr, yr;
    if (followBox.checked) {
      const bx = frame.pose[0], by = frame.pose[1];
      xr = [bx - FOLLOW_HALF_M, bx + FOLLOW_HALF_M]; yr = [by - FOLLOW_HALF_M, by + FOLLOW_HALF_M];
    } else {
      xr = [tx[0], tx[tx.length - 1]]; yr = [ty[0], ty[ty.length - 1]];
    }
    const zc = frame.com[2], zr = [zc + Z_LOW_M, zc + Z_HIGH_M];
    s.xaxis.range = xr; s.yaxis.range = yr; s.zaxis.range = zr;
    const unit = Math.max(xr[1] - xr[0], yr[1] - yr[0]);
    s.aspectratio = { x: (xr[1] - xr[0]) / unit, y: (yr[1] - yr[0]) / unit, z: (zr[1] - zr[0]) / unit };
    return layout;
  }

  // time series beside the scene: one figure, five rows on a shared time axis, a cursor line
  function seriesFigure() {
    const S = D.series, t = S.t, traces = [];
    const line = function (y, name, axis, style) {
      traces.push(Object.assign({ type: "scatter", mode: "lines", x: t, y: y, name: name, xaxis: "x", yaxis: axis,
        line: { width: 1 } }, style || {}));
    };
    D.tracked_joints.forEach(function (j, n) {
      const c = n ? "rgb(44,160,44)" : "rgb(255,127,14)";
      line(S.q[j], j + " q", "y", { line: { width: 1, color: c } });
      line(S.qref[j], j + " q_ref", "y", { line: { width: 1, color: c, dash: "dash" } });
    });
    line(S.roll_deg, "roll", "y2"); line(S.pitch_deg, "pitch", "y2");
    D.legs.forEach(function (leg) { line(S.force_n[leg], leg + " F_n", "y3"); });
    line(S.power_in_W, "consumed Σ max(τq̇, 0)", "y4", { line: { width: 1, color: "rgb(220,50,40)" } });
    line(S.power_out_W, "regenerated Σ min(τq̇, 0)", "y4", { line: { width: 1, color: "rgb(40,90,220)" } });
    line(S.margin_cm, judged + " margin", "y5", { line: { width: 1, color: "black" } });
    const rows = [["joint tracking [rad]", [0.82, 1.0]], ["attitude [deg]", [0.62, 0.78]],
      ["foot F_n [N]", [0.42, 0.58]], ["joint power [W]", [0.22, 0.38]], [judged + " margin [cm]", [0.0, 0.18]]];
    const layout = { margin: { l: 55, r: 10, t: 10, b: 30 }, showlegend: true,
      legend: { font: { size: 9 }, orientation: "h", y: -0.08 }, xaxis: { title: "time [s]", anchor: "y5" },
      shapes: [cursor(0)] };
    rows.forEach(function (row, n) {
      layout["yaxis" + (n ? n + 1 : "")] = { title: { text: row[0], font: { size: 10 } }, domain: row[1],
        tickfont: { size: 9 } };
    });
    return [traces, layout];
  }

  function cursor(t) {
    return { type: "line", xref: "x", yref: "paper", x0: t, x1: t, y0: 0, y1: 1,
      line: { color: "rgb(80,80,80)", width: 1.5 } };
  }

  document.getElementById("power").style.gridTemplateColumns = "repeat(" + D.power_columns + ", 1fr)";
  const powerBars = D.joint_names.map(function (name) {
    const row = document.createElement("div");
    row.className = "pw";
    row.innerHTML = '<span class="name">' + name + '</span><span class="bar"></span><span class="val"></span>';
    document.getElementById("power").appendChild(row);
    return row;
  });

  function drawSide(frame, t) {
    const stable = frame.stable;
    stability.dataset.stable = stable ? "true" : "false";
    const m = frame.margin_m === null ? "no support" : "margin " + (100 * frame.margin_m).toFixed(1) + " cm";
    const where = stable ? D.stability.on : D.stability.off;
    stability.textContent = (stable ? "stable: " : "UNSTABLE: ") + frame.indicator + " " + where +
      " the support polygon (" + m + ")";
    frame.power.forEach(function (p, n) {
      const bar = powerBars[n].children[1];
      bar.style.width = (60 * Math.min(1, Math.abs(p) / D.power_scale_W)).toFixed(0) + "px";
      bar.style.background = p >= 0 ? "rgb(220,50,40)" : "rgb(40,90,220)";
      powerBars[n].children[2].textContent = p.toFixed(1) + " W";
    });
    clock.textContent = "t = " + t.toFixed(3) + " s";
    slider.value = String(t);
  }

  let drawing = Promise.resolve();
  function setTime(t) {
    t = Math.min(Math.max(Number(t) || 0, 0), D.duration_s);
    const n = Math.min(nFrames - 1, Math.max(0, Math.round(t / D.frame_dt_s)));
    replay.time_s = t;
    replay.frame = n;
    const frame = D.frames[n];
    drawSide(frame, t);
    drawing = Promise.all([
      Plotly.react(scene, sceneTraces(frame), sceneLayout(frame)),
      Plotly.relayout(plots, { shapes: [cursor(D.t0_s + t)] }),
    ]).then(afterPaint);
    return drawing;
  }
  replay.drawn = function () { return drawing; };

  // playback: simulated time advances with the wall clock times the speed
  let playing = false, lastMs = null;
  function tick(nowMs) {
    if (playing) {
      if (lastMs !== null) {
        const t = replay.time_s + (nowMs - lastMs) / 1000 * Number(speedSelect.value);
        if (t >= D.duration_s) { playing = false; playButton.textContent = "play"; }
        setTime(Math.min(t, D.duration_s));
      }
      lastMs = nowMs;
    } else {
      lastMs = null;
    }
    requestAnimationFrame(tick);
  }
  playButton.addEventListener("click", function () {
    if (!playing && replay.time_s >= D.duration_s) setTime(0);
    playing = !playing;
    playButton.textContent = playing ? "pause" : "play";
  });
  slider.addEventListener("input", function () { setTime(Number(slider.value)); });
  followBox.addEventListener("change", function () { setTime(replay.time_s); });

  document.querySelector(".legend").textContent = "arrows: foot forces (robot weight = " +
    (D.arrow_m_per_N * D.weight_N).toFixed(2) + " m) · green: support polygon of the " +
    (zmpJudged ? "loaded soles" : "feet in contact") + " · " +
    "diamond: COM ground projection" + (zmpJudged ? "" : " (red when unstable)") + " · magenta cross: ZMP " +
    "(centre of pressure" + (zmpJudged ? "; red when unstable" : "") + ") · " +
    "joint dots and bars: power τ·q̇, red = consuming, blue = regenerating, size ∝ |P|";
  const first = D.frames[0], series = seriesFigure();
  replay.timing = { start_ms: performance.now() };
  Promise.all([
    Plotly.newPlot(scene, sceneTraces(first), sceneLayout(first), { displaylogo: false, responsive: true }),
    Plotly.newPlot(plots, series[0], series[1], { displaylogo: false, responsive: true }),
  ]).then(function () {  // frame 0 is drawn: only the side panel and the clock to fill in
    replay.timing.plotted_ms = performance.now();
    drawSide(first, 0);
    return afterPaint();
  }).then(function () {
      replay.timing.ready_ms = performance.now();
      replay.ready = true;
      requestAnimationFrame(tick);
    });

  // resolves once the browser has painted the frames drawn so far (two animation frames later)
  function afterPaint() {
    return new Promise(function (resolve) { requestAnimationFrame(function () { requestAnimationFrame(resolve); }); });
  }
  replay.afterPaint = afterPaint;
})();
