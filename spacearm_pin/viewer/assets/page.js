// spacearm view: the curves beside meshcat's 3-D scene, a cursor that follows the animation,
// click (or drag) on a plot to seek, the tool-axes and satellite-axes toggles and, on the live
// server, joint sliders.
//
// Reads its data from <script id="spacearm-data" type="application/json"> (viewer/curves.py and
// viewer/page.py) and meshcat's global `viewer` (viewer.animator: time, seek(t), display_progress(t),
// duration, pause()). Animation (clip) time a [s] shows the motion at t0 + speedup * a.
//
// Test hook (tests/test_viewer_page.py): window.spacearmPage = {motionTime(), seekMotion(t),
// cursorX(panel), plotBox(panel), xOf(panel, t), panels, state: {posing, lastPose}, ready}.
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("spacearm-data").textContent);
  const COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf"];
  const MARGIN = {left: 58, right: 10, top: 8, bottom: 22};
  const HEIGHT = 130;  // CSS pixels of a plot
  const CURSOR = "#d00000";
  const side = document.getElementById("spacearm-plots");
  const timeLabel = document.getElementById("spacearm-time");
  const C = D.curves;
  const panels = [];
  const state = {posing: false, lastPose: null};  // the sliders' requests: one in flight, the latest next
  let drawnTime = NaN;

  function animator() { return (typeof viewer !== "undefined" && viewer.animator) || null; }
  function motionTime() {
    const a = animator();
    if (C.time.pose !== null && C.time.pose !== undefined && !(a && a.actions.length)) return C.time.pose;  // a still pose
    return C.time.t0 + C.time.speedup * (a ? a.time : 0);
  }
  function seekMotion(t) {
    const a = animator();
    if (!a) return;
    t = Math.max(C.time.t0, Math.min(C.time.t1, t));
    const clip = Math.min((t - C.time.t0) / C.time.speedup, a.duration || 0);
    a.seek(clip);
    a.display_progress(clip);  // seek() moves the clips, not the time the scrubber shows
  }

  function niceTicks(lo, hi, count) {
    const raw = (hi - lo) / Math.max(1, count);
    const step0 = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * step0).find((s) => s >= raw) || raw;
    const ticks = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) ticks.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    return ticks;
  }
  function fmt(v) { return Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(1) : String(+v.toPrecision(4)); }

  function makePanel(spec, index) {
    const box = document.createElement("div");
    box.className = "spacearm-panel";
    const title = document.createElement("div");
    title.className = "spacearm-title";
    title.textContent = `${spec.title} [${spec.unit}]`;
    const canvas = document.createElement("canvas");
    canvas.id = `spacearm-plot-${index}`;
    const legend = document.createElement("div");
    legend.className = "spacearm-legend";
    if (spec.series.length > 1 || spec.limits.length) {
      spec.series.forEach((s, k) => {
        const item = document.createElement("span");
        item.innerHTML = `<i style="background:${COLORS[k % COLORS.length]}"></i>`;
        item.appendChild(document.createTextNode(s.label));
        legend.appendChild(item);
      });
      if (spec.limits.length) legend.appendChild(document.createTextNode(" - - limits"));
      if (C.marks.length) legend.appendChild(document.createTextNode(" \u00b7\u00b7 waypoints"));
    }
    if (C.contact) legend.appendChild(document.createTextNode(` | red: ${C.contact.label}`));
    box.append(title, canvas, legend);
    if (spec.note) {
      const note = document.createElement("div");
      note.className = "spacearm-note";
      note.textContent = spec.note;
      box.appendChild(note);
    }
    side.appendChild(box);
    const panel = {spec, canvas, base: document.createElement("canvas"), cursorX: NaN};
    let dragging = false;
    const seekAt = (event) => {
      const rect = canvas.getBoundingClientRect();
      seekMotion(panel.tOf(event.clientX - rect.left));
    };
    canvas.addEventListener("mousedown", (e) => { dragging = true; seekAt(e); });
    canvas.addEventListener("mousemove", (e) => { if (dragging) seekAt(e); });
    window.addEventListener("mouseup", () => { dragging = false; });
    return panel;
  }

  function drawBase(panel) {
    const {spec, canvas, base} = panel;
    const dpr = window.devicePixelRatio || 1;
    const width = Math.max(120, canvas.parentElement.clientWidth);
    for (const c of [canvas, base]) { c.width = width * dpr; c.height = HEIGHT * dpr; }
    canvas.style.width = `${width}px`;
    canvas.style.height = `${HEIGHT}px`;
    const g = base.getContext("2d");
    g.scale(dpr, dpr);
    let lo = Infinity, hi = -Infinity;
    for (const s of spec.series) for (const v of s.values) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    for (const l of spec.limits) { lo = Math.min(lo, l.value); hi = Math.max(hi, l.value); }
    if (!(hi > lo)) { const m = Math.max(1e-9, Math.abs(hi)) * 0.1 + 1e-9; lo -= m; hi += m; }
    const pad = (hi - lo) * 0.06; lo -= pad; hi += pad;
    const t0 = C.time.t0, t1 = C.time.t1 > C.time.t0 ? C.time.t1 : C.time.t0 + 1;
    const x0 = MARGIN.left, x1 = width - MARGIN.right, y0 = MARGIN.top, y1 = HEIGHT - MARGIN.bottom;
    const X = (t) => x0 + (t - t0) / (t1 - t0) * (x1 - x0);
    const Y = (v) => y1 - (v - lo) / (hi - lo) * (y1 - y0);
    panel.xOf = X;
    panel.tOf = (x) => t0 + (x - x0) / (x1 - x0) * (t1 - t0);
    panel.box = {left: x0, right: x1, top: y0, bottom: y1};
    g.fillStyle = "#fff"; g.fillRect(0, 0, width, HEIGHT);
    g.font = "10px sans-serif"; g.fillStyle = "#333"; g.strokeStyle = "#e4e4e4"; g.lineWidth = 1;
    g.textAlign = "right"; g.textBaseline = "middle";
    for (const v of niceTicks(lo, hi, 4)) {
      g.beginPath(); g.moveTo(x0, Y(v)); g.lineTo(x1, Y(v)); g.stroke(); g.fillText(fmt(v), x0 - 4, Y(v));
    }
    g.textAlign = "center"; g.textBaseline = "top";
    for (const t of niceTicks(t0, t1, 6)) {
      g.beginPath(); g.moveTo(X(t), y0); g.lineTo(X(t), y1); g.stroke(); g.fillText(fmt(t), X(t), y1 + 3);
    }
    g.textAlign = "right"; g.fillText("t [s]", x0 - 4, y1 + 3);  // under the value labels, clear of the ticks
    g.save(); g.beginPath(); g.rect(x0, y0, x1 - x0, y1 - y0); g.clip();
    g.strokeStyle = "#888"; g.setLineDash([2, 3]);
    for (const m of C.marks) { g.beginPath(); g.moveTo(X(m), y0); g.lineTo(X(m), y1); g.stroke(); }
    if (C.contact) {  // the first contact: a red dash-dot line from its time on
      g.save(); g.strokeStyle = "#d00"; g.lineWidth = 2; g.setLineDash([8, 3, 2, 3]);
      g.beginPath(); g.moveTo(X(C.contact.t), y0); g.lineTo(X(C.contact.t), y1); g.stroke(); g.restore();
    }
    g.setLineDash([6, 4]); g.lineWidth = 1.2;
    for (const l of spec.limits) {  // a limit several joints share is drawn grey, not in the last one's colour
      const shared = spec.limits.some((o) => o.series !== l.series && Math.abs(o.value - l.value) <= 1e-9 * (1 + Math.abs(l.value)));
      g.strokeStyle = spec.series.length > 1 && !shared ? COLORS[l.series % COLORS.length] : "#555";
      g.beginPath(); g.moveTo(x0, Y(l.value)); g.lineTo(x1, Y(l.value)); g.stroke();
    }
    g.setLineDash([]); g.lineWidth = 1.5;
    spec.series.forEach((s, k) => {
      g.strokeStyle = spec.series.length > 1 ? COLORS[k % COLORS.length] : "#000";
      g.beginPath();
      s.values.forEach((v, i) => { const x = X(spec.t[i]), y = Y(v); if (i) g.lineTo(x, y); else g.moveTo(x, y); });
      g.stroke();
    });
    g.restore();
    g.strokeStyle = "#999"; g.strokeRect(x0, y0, x1 - x0, y1 - y0);
    panel.cursorX = NaN;
  }

  function drawCursor(panel, t) {
    const g = panel.canvas.getContext("2d");
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.drawImage(panel.base, 0, 0);
    const dpr = window.devicePixelRatio || 1;
    g.scale(dpr, dpr);
    const x = panel.xOf(t);
    g.strokeStyle = CURSOR; g.lineWidth = 2;
    g.beginPath(); g.moveTo(x, panel.box.top); g.lineTo(x, panel.box.bottom); g.stroke();
    panel.cursorX = x;
  }

  function redraw() { panels.forEach(drawBase); drawnTime = NaN; }
  function tick() {
    const t = motionTime();
    if (t !== drawnTime) {
      panels.forEach((p) => drawCursor(p, t));
      drawnTime = t;
      const lapse = C.time.speedup > 1 ? ` (time-lapse: the animation plays ${C.time.speedup.toPrecision(3)}x faster)` : "";
      if (timeLabel) timeLabel.textContent = `t = ${t.toFixed(2)} s${lapse}`;
    }
    requestAnimationFrame(tick);
  }

  function axesButton(id, path, what, visible) {  // a button that hides and shows a node of the scene
    const button = document.getElementById(id);
    if (!button || !path) { if (button) button.remove(); return; }
    let shown = visible;
    const label = () => { button.textContent = shown ? `hide ${what}` : `show ${what}`; };
    label();
    button.addEventListener("click", () => {
      shown = !shown;
      viewer.set_property(path, "visible", shown);
      viewer.set_dirty();
      label();
    });
  }
  function toolAxesButton() {
    axesButton("spacearm-axes", D.axes_path, "tool axes", D.axes_visible);
    axesButton("spacearm-satellite-axes", D.satellite_axes_path, "satellite axes", true);
  }

  function sliders() {
    const L = D.live;
    const box = document.getElementById("spacearm-sliders");
    if (!L || !box) return;
    const head = document.createElement("div");
    head.className = "spacearm-title";
    head.textContent = "pose by hand (pauses the animation; forward kinematics by the server)";
    box.appendChild(head);
    const out = document.createElement("div");
    out.id = "spacearm-tool";
    out.textContent = "move a slider: the tool position [m] appears here";
    const q = L.q0.slice();
    let busy = false, pending = false;
    async function post() {
      if (busy) { pending = true; return; }
      busy = true; state.posing = true;
      try {
        const reply = await fetch(L.endpoint, {method: "POST", body: JSON.stringify({q}),
          headers: {"Content-Type": "application/json", "X-Spacearm-Token": L.token}});
        const body = await reply.json();
        if (!reply.ok) throw new Error(body.error || reply.statusText);
        state.lastPose = body;
        const p = body.position.map((v) => v.toFixed(4)).join(", ");
        out.className = ""; out.textContent = `${body.frame} at (${p}) m in ${body.base_frame}`;
      } catch (error) {
        out.className = "spacearm-error"; out.textContent = `pose not set: ${error.message}`;
      }
      busy = false;
      if (pending) { pending = false; post(); } else state.posing = false;
    }
    L.joints.forEach((joint, k) => {
      const row = document.createElement("label");
      const name = document.createElement("span");
      name.textContent = joint.name;
      const input = Object.assign(document.createElement("input"),
        {type: "range", min: joint.min, max: joint.max, step: "any", value: q[k]});
      const value = document.createElement("output");
      const show = () => { value.textContent = `${(+input.value).toFixed(3)} ${joint.unit}`; };
      show();
      input.addEventListener("input", () => {
        q[k] = +input.value; show();
        const a = animator(); if (a && a.playing) a.pause();
        post();
      });
      row.append(name, input, value);
      box.appendChild(row);
    });
    box.appendChild(out);
  }

  toolAxesButton();
  sliders();
  if (C) {
    C.panels.forEach((spec, i) => panels.push(makePanel(spec, i)));
    redraw();
    window.addEventListener("resize", redraw);
    requestAnimationFrame(tick);
  }
  window.spacearmPage = {
    motionTime, seekMotion, panels, state,
    cursorX: (i) => panels[i].cursorX,
    plotBox: (i) => { const r = panels[i].canvas.getBoundingClientRect(); const b = panels[i].box;
      return {left: r.left + b.left, right: r.left + b.right, top: r.top + b.top, bottom: r.top + b.bottom}; },
    xOf: (i, t) => panels[i].canvas.getBoundingClientRect().left + panels[i].xOf(t),
    ready: true,
  };
})();
