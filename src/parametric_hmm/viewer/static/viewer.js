// phmm view: the page (state, setting plane, requests, recognition, wiring); movement.js draws
// the movement. Plain JavaScript, no libraries, no network but its own server.
"use strict";

const state = {
  models: [],
  model: null,         // the description of the selected model (GET /api/models)
  setting: null,       // the setting asked for (array)
  movement: null,      // the last synthesis: {setting, frames, std, rate, clipped}
  recording: null,     // the picked recording: {frames, rate, label, setting}
  recognition: null,   // the last recognition (POST /api/recognize)
  playing: true,
  frame: 0,            // index into the movement being shown
  clock: 0,            // animation time, seconds
  lastTick: null,
  view: { azimuth: -0.5, elevation: 0.75 },
  bounds: null,        // 3-D bounding box of what has been shown for this model
  inFlight: false,     // a synthesis request is under way
  pending: null,       // the setting to synthesize when it returns
  counters: { syntheses: 0, renders: 0, animationFrames: 0 },
};
window.phmmViewer = state;  // for scripts and tests

const $ = (id) => document.getElementById(id);

function escapeHTML(text) {
  // Labels and names come from data files: never let them be markup.
  return String(text).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}

function setStatus(text) {
  $("status").textContent = text;
}

async function getJSON(url, options) {
  const response = await fetch(url, options);
  const payload = await response.json();
  if (!response.ok) throw new Error(payload.error || `${response.status}`);
  return payload;
}
// --------------------------------------------------------- the setting plane

function planeGeometry() {
  const canvas = $("plane");
  const { lower, upper } = state.model.plane;
  const pad = 28;
  const ax = 0, ay = state.model.n_parameters > 1 ? 1 : null;
  const w = canvas.width - 2 * pad, h = canvas.height - 2 * pad;
  const sx = w / (upper[ax] - lower[ax]);
  const sy = ay === null ? 1 : h / (upper[ay] - lower[ay]);
  return {
    canvas, pad, ax, ay,
    toCanvas(p) {
      const x = pad + (p[ax] - lower[ax]) * sx;
      const y = ay === null ? canvas.height / 2 : canvas.height - pad - (p[ay] - lower[ay]) * sy;
      return [x, y];
    },
    toSetting(cx, cy) {
      const p = state.setting ? state.setting.slice() : lower.slice();
      p[ax] = lower[ax] + (cx - pad) / sx;
      if (ay !== null) p[ay] = lower[ay] + (canvas.height - pad - cy) / sy;
      return p;
    },
  };
}

function sizePlane(canvas) {
  // Equal scale on both axes when their units are alike (aspect within 1:4).
  const { lower, upper } = state.model.plane;
  if (state.model.n_parameters < 2) { canvas.height = 80; return; }
  const aspect = (upper[1] - lower[1]) / (upper[0] - lower[0]);
  const shown = aspect > 4 || aspect < 0.25 ? 0.6 : aspect;
  canvas.height = Math.round(56 + Math.min(1.3, Math.max(0.3, shown)) * (canvas.width - 56));
}

function drawMarker(ctx, xy, colour, kind) {
  ctx.strokeStyle = colour;
  ctx.lineWidth = 2;
  ctx.beginPath();
  if (kind === "cross") {
    ctx.moveTo(xy[0] - 7, xy[1] - 7); ctx.lineTo(xy[0] + 7, xy[1] + 7);
    ctx.moveTo(xy[0] - 7, xy[1] + 7); ctx.lineTo(xy[0] + 7, xy[1] - 7);
  } else {
    ctx.arc(xy[0], xy[1], 7, 0, 2 * Math.PI);
  }
  ctx.stroke();
}

function drawAxes(ctx, g) {
  const { lower, upper } = state.model.range;
  ctx.fillStyle = "#444";
  ctx.font = "11px sans-serif";
  const lo = g.toCanvas(state.model.plane.lower), hi = g.toCanvas(state.model.plane.upper);
  ctx.textAlign = "center";
  for (const value of [lower[g.ax], upper[g.ax]]) {
    const p = state.model.plane.lower.slice(); p[g.ax] = value;
    ctx.fillText(value.toFixed(2), g.toCanvas(p)[0], lo[1] + 14);
  }
  if (g.ay !== null) {
    ctx.textAlign = "right";
    for (const value of [lower[g.ay], upper[g.ay]]) {
      const p = state.model.plane.lower.slice(); p[g.ay] = value;
      ctx.fillText(value.toFixed(2), lo[0] - 3, g.toCanvas(p)[1] + 4);
    }
  }
  ctx.strokeStyle = "#bbb";
  ctx.strokeRect(lo[0], hi[1], hi[0] - lo[0], (g.ay === null ? 0 : lo[1] - hi[1]));
}

function drawPlane() {
  const g = planeGeometry();
  const ctx = g.canvas.getContext("2d");
  ctx.clearRect(0, 0, g.canvas.width, g.canvas.height);
  const { lower, upper } = state.model.range;
  const a = g.toCanvas(lower), b = g.toCanvas(upper);
  ctx.fillStyle = "#eef4fa";
  ctx.fillRect(a[0], b[1], b[0] - a[0], g.ay === null ? 1 : a[1] - b[1]);
  drawAxes(ctx, g);
  const third = state.model.n_parameters > 2 ? 2 : null;
  for (const s of state.model.exemplar_settings) {
    const xy = g.toCanvas(s);
    const near = third === null || !state.setting ||
      Math.abs(s[third] - state.setting[third]) <= 0.26 * (upper[third] - lower[third]);
    ctx.fillStyle = near ? "#222" : "#bbb";
    ctx.beginPath(); ctx.arc(xy[0], xy[1], 4, 0, 2 * Math.PI); ctx.fill();
  }
  if (state.recording && state.recording.setting.length === state.model.n_parameters) {
    drawMarker(ctx, g.toCanvas(state.recording.setting), "#27ae60", "circle");
  }
  const rec = state.recognition;
  if (rec && rec.label === state.model.name) {
    drawMarker(ctx, g.toCanvas(rec.setting), "#8e44ad", "cross");
  }
  if (state.movement) {
    const xy = g.toCanvas(state.movement.setting);
    ctx.strokeStyle = "#c0392b"; ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(xy[0] - 10, xy[1]); ctx.lineTo(xy[0] + 10, xy[1]);
    ctx.moveTo(xy[0], xy[1] - 10); ctx.lineTo(xy[0], xy[1] + 10);
    ctx.stroke();
    ctx.beginPath(); ctx.arc(xy[0], xy[1], 5, 0, 2 * Math.PI); ctx.stroke();
  }
}

function formatSetting(p) {
  return "(" + p.map((v) => v.toFixed(3)).join(", ") + ")";
}

// -------------------------------------------------------------- synthesis

function requestSynthesis(setting) {
  // One request at a time; while one is under way only the latest setting waits.
  if (state.inFlight) { state.pending = setting; return; }
  state.inFlight = true;
  const p = setting.map((v) => v.toPrecision(12)).join(",");
  const url = `/api/synthesize?model=${encodeURIComponent(state.model.name)}&p=${p}&clip=1`;
  getJSON(url).then((movement) => {
    if (movement.model !== state.model.name) return;
    showMovement(movement);
    setStatus("");
  }).catch((error) => setStatus(error.message)).finally(() => {
    state.inFlight = false;
    if (state.pending) {
      const next = state.pending;
      state.pending = null;
      requestSynthesis(next);
    }
  });
}

function showMovement(movement) {
  const progress = state.movement ? state.frame / Math.max(1, state.movement.frames.length - 1) : 0;
  state.movement = movement;
  state.counters.syntheses += 1;
  const n = movement.frames.length;
  state.frame = Math.min(n - 1, Math.round(progress * (n - 1)));
  state.clock = state.frame / movement.rate;
  growBounds(movement.frames, pointLayout(state.model));
  $("time").max = String(n - 1);
  $("setting-text").textContent =
    formatSetting(movement.setting) + (movement.clipped ? " (nearest allowed)" : "");
  drawPlane();
  render();
}

function setSetting(setting) {
  state.setting = setting;
  requestSynthesis(setting);
}
function render() {
  drawSkeleton();
  drawBand();
  if (state.movement) {
    $("time").value = String(state.frame);
    const rate = state.movement.rate;
    $("time-text").textContent =
      `${(state.frame / rate).toFixed(2)} s  frame ${state.frame + 1}/${state.movement.frames.length}`;
  }
  state.counters.renders += 1;
}

function tick(now) {
  state.counters.animationFrames += 1;
  if (state.lastTick !== null && state.playing && state.movement) {
    state.clock += (now - state.lastTick) / 1000;
    const n = state.movement.frames.length;
    const frame = Math.floor(state.clock * state.movement.rate) % n;
    if (frame !== state.frame) { state.frame = frame; render(); }
  }
  state.lastTick = now;
  requestAnimationFrame(tick);
}

// ----------------------------------------------------------- recognition

function drawSurface(surface) {
  const canvas = $("surface");
  canvas.hidden = false;
  canvas.height = $("plane").height;
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const g = planeGeometry();
  // Colour: nats below the maximum on a log scale, from red (the maximum) to white
  // (as far below as the 20th percentile, or further).
  const values = surface.log_likelihood.flat().filter((v) => v !== null).sort((a, b) => a - b);
  const top = values[values.length - 1];
  const span = Math.log1p(Math.max(top - values[Math.floor(0.2 * (values.length - 1))], 1e-9));
  const shadeOf = (v) => Math.max(0, 1 - Math.log1p(top - v) / span);
  const [xs, ys] = [surface.axes[0], surface.axes[1] || [state.model.plane.lower[1] || 0]];
  const dx = (xs[1] - xs[0]) / 2, dy = ys.length > 1 ? (ys[1] - ys[0]) / 2 : 0;
  const setting = state.model.plane.lower.slice();
  surface.fixed.forEach((v, k) => { setting[2 + k] = v; });
  for (let i = 0; i < xs.length; i++) {
    for (let j = 0; j < ys.length; j++) {
      const v = surface.axes.length > 1 ? surface.log_likelihood[i][j] : surface.log_likelihood[i];
      if (v === null) continue;
      const t = shadeOf(v);
      setting[0] = xs[i] - dx; setting[1] = ys[j] + dy;
      const a = g.toCanvas(setting);
      setting[0] = xs[i] + dx; setting[1] = ys[j] - dy;
      const b = g.toCanvas(setting);
      const shade = Math.round(255 * (1 - t));
      ctx.fillStyle = `rgb(255, ${shade}, ${Math.round(shade * 0.6)})`;
      ctx.fillRect(a[0], a[1], b[0] - a[0] + 1, (surface.axes.length > 1 ? b[1] - a[1] : 16) + 1);
    }
  }
  drawAxes(ctx, g);
  const rec = state.recognition;
  drawMarker(ctx, g.toCanvas(rec.setting), "#8e44ad", "cross");
  if (state.recording && state.recording.setting.length === rec.setting.length &&
      state.recording.label === rec.label) {
    drawMarker(ctx, g.toCanvas(state.recording.setting), "#27ae60", "circle");
  }
  $("surface-caption").hidden = false;
  $("surface-caption").textContent =
    `log P(movement | ${surface.model} at p): red at the maximum (${top.toFixed(0)} nats), ` +
    `white ${Math.expm1(span).toFixed(0)} nats below it or more (log scale). ` +
    "Cross: the estimate; circle: the recording's true setting.";
}

function showRecognition(result) {
  state.recognition = result;
  const rows = Object.entries(result.probabilities).map(([label, p]) =>
    `<tr><td>${escapeHTML(label)}</td><td>${p.toFixed(3)}</td>` +
    `<td><span class="bar" style="width:${Math.round(120 * p)}px"></span></td></tr>`).join("");
  const truth = state.recording
    ? ` (recorded: ${escapeHTML(state.recording.label)} at ` +
      `${formatSetting(state.recording.setting)})` : "";
  $("recognition").innerHTML =
    `<p>Recognized <b data-testid="recognized-label">${escapeHTML(result.label)}</b> at ` +
    `<span data-testid="recognized-setting">${formatSetting(result.setting)}</span>${truth}</p>` +
    `<table data-testid="probabilities">${rows}</table>`;
  if (result.label && result.label !== state.model.name) {
    $("model").value = result.label;
    selectModel(result.label, result.setting);
  } else if (result.label) {
    setSetting(result.setting);
  }
  if (result.surface) drawSurface(result.surface);
}

async function recognizeRecording() {
  const index = $("recording").value;
  if (index === "") return;
  setStatus("recognizing…");
  try {
    state.recording = await getJSON(`/api/recordings/${index}`);
    const body = JSON.stringify({ frames: state.recording.frames, rate: state.recording.rate });
    const result = await getJSON("/api/recognize", {
      method: "POST", headers: { "Content-Type": "application/json" }, body,
    });
    growBounds(state.recording.frames, pointLayout(state.model));
    showRecognition(result);
    setStatus("");
  } catch (error) {
    setStatus(error.message);
  }
}

// ------------------------------------------------------------- the wiring

function selectModel(name, setting) {
  state.model = state.models.find((m) => m.name === name);
  state.bounds = null;
  state.movement = null;
  const plane = $("plane");
  sizePlane(plane);
  const third = state.model.n_parameters > 2;
  $("third").hidden = !third;
  const { lower, upper } = state.model.range;
  const start = setting || lower.map((lo, k) => (lo + upper[k]) / 2);
  if (third) {
    const { lower: pl, upper: pu } = state.model.plane;
    $("third-label").textContent = `p3 (${pl[2].toFixed(2)} to ${pu[2].toFixed(2)})`;
    $("third-slider").value = String(Math.round(1000 * (start[2] - pl[2]) / (pu[2] - pl[2])));
  }
  if (state.recording) growBounds(state.recording.frames, pointLayout(state.model));
  setSetting(start);
  drawPlane();
}

function wirePlane() {
  const plane = $("plane");
  let dragging = false;
  const at = (event) => {
    // offsetX/Y: CSS pixels from the canvas's content edge (inside its border).
    const g = planeGeometry();
    const cx = event.offsetX * (plane.width / plane.clientWidth);
    const cy = event.offsetY * (plane.height / plane.clientHeight);
    setSetting(g.toSetting(cx, cy));
  };
  plane.addEventListener("pointerdown", (event) => {
    dragging = true;
    plane.setPointerCapture(event.pointerId);
    at(event);
  });
  plane.addEventListener("pointermove", (event) => { if (dragging) at(event); });
  plane.addEventListener("pointerup", () => { dragging = false; });
  plane.addEventListener("pointercancel", () => { dragging = false; });
  $("third-slider").addEventListener("input", (event) => {
    const { lower, upper } = state.model.plane;
    const p = state.setting.slice();
    p[2] = lower[2] + (Number(event.target.value) / 1000) * (upper[2] - lower[2]);
    setSetting(p);
  });
}

function wireView() {
  const canvas = $("skeleton");
  let last = null;
  canvas.addEventListener("pointerdown", (event) => {
    last = [event.clientX, event.clientY];
    canvas.setPointerCapture(event.pointerId);
  });
  canvas.addEventListener("pointermove", (event) => {
    if (!last) return;
    state.view.azimuth += 0.01 * (event.clientX - last[0]);
    state.view.elevation = Math.max(-1.5, Math.min(1.5,
      state.view.elevation + 0.01 * (event.clientY - last[1])));
    last = [event.clientX, event.clientY];
    render();
  });
  canvas.addEventListener("pointerup", () => { last = null; });
  $("play").addEventListener("click", () => {
    state.playing = !state.playing;
    $("play").textContent = state.playing ? "Pause" : "Play";
    state.clock = state.movement ? state.frame / state.movement.rate : 0;
  });
  $("time").addEventListener("input", (event) => {
    state.frame = Number(event.target.value);
    if (state.movement) state.clock = state.frame / state.movement.rate;
    render();
  });
}

async function main() {
  wirePlane();
  wireView();
  try {
    state.models = (await getJSON("/api/models")).models;
    const recordings = (await getJSON("/api/recordings")).recordings;
    $("model").innerHTML =
      state.models.map((m) => `<option>${escapeHTML(m.name)}</option>`).join("");
    $("model").addEventListener("change", (event) => selectModel(event.target.value));
    $("recording").innerHTML = recordings.length
      ? recordings.map((r) => `<option value="${r.index}">#${r.index} ${escapeHTML(r.label)} at ` +
        `${formatSetting(r.setting)}, ${r.n_frames} frames</option>`).join("")
      : "<option value=''>none (start with --data FILE.npz)</option>";
    $("recognize").disabled = !recordings.length;
    $("recognize").addEventListener("click", recognizeRecording);
    selectModel(state.models[0].name);
  } catch (error) {
    setStatus(error.message);
  }
  requestAnimationFrame(tick);
}

main();
