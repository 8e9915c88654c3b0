// phmm view: the movement's 3-D view and its fingertip band (plain JavaScript).
// Loaded before viewer.js; reads the page's `state` when called.
"use strict";

// ------------------------------------------------------------------ geometry

function pointLayout(model) {
  // Columns per point and the names of the points, in chain order.
  const names = model.point_names.length ? model.point_names : null;
  let width = names ? model.n_dims / names.length : (model.n_dims % 3 === 0 ? 3 : 2);
  if (!Number.isInteger(width) || width < 2 || width > 3) width = model.n_dims % 3 === 0 ? 3 : 2;
  const count = Math.floor(model.n_dims / width);
  const labels = names && names.length === count ? names : [...Array(count).keys()].map(String);
  let tip = labels.indexOf("index_tip");
  if (tip < 0) tip = count - 1;
  return { width, count, labels, tip };
}

function pointAt(frame, k, width) {
  return [frame[k * width], frame[k * width + 1], width === 3 ? frame[k * width + 2] : 0];
}

function growBounds(frames, layout) {
  let b = state.bounds || { lo: [Infinity, Infinity, Infinity], hi: [-Infinity, -Infinity, -Infinity] };
  for (const frame of frames) {
    for (let k = 0; k < layout.count; k++) {
      const p = pointAt(frame, k, layout.width);
      for (let a = 0; a < 3; a++) {
        b.lo[a] = Math.min(b.lo[a], p[a]);
        b.hi[a] = Math.max(b.hi[a], p[a]);
      }
    }
  }
  state.bounds = b;
}

function projector(canvas, plane) {
  // Orthographic view turned by azimuth about z (up) and tilted by elevation,
  // framing what has been shown (and the setting plane when it is drawn).
  const b = { lo: state.bounds.lo.slice(), hi: state.bounds.hi.slice() };
  if (plane) {
    for (let a = 0; a < 2; a++) {
      b.lo[a] = Math.min(b.lo[a], plane.lower[a]);
      b.hi[a] = Math.max(b.hi[a], plane.upper[a]);
    }
  }
  const centre = [0, 1, 2].map((a) => (b.lo[a] + b.hi[a]) / 2);
  const size = Math.max(...[0, 1, 2].map((a) => b.hi[a] - b.lo[a]), 1e-9);
  const scale = 0.8 * Math.min(canvas.width, canvas.height) / size;
  const ca = Math.cos(state.view.azimuth), sa = Math.sin(state.view.azimuth);
  const ce = Math.cos(state.view.elevation), se = Math.sin(state.view.elevation);
  return { scale, project(p) {
    const x = p[0] - centre[0], y = p[1] - centre[1], z = p[2] - centre[2];
    const u = ca * x - sa * y;
    const depth = sa * x + ca * y;
    const v = ce * z + se * depth;
    return [canvas.width / 2 + scale * u, canvas.height / 2 - scale * v];
  } };
}

// --------------------------------------------------------- the 3-D skeleton

function drawFloor(ctx, proj) {
  const b = state.bounds;
  const z = b.lo[2];
  ctx.strokeStyle = "#e3e3e3"; ctx.lineWidth = 1;
  const steps = 6;
  for (let i = 0; i <= steps; i++) {
    const fx = b.lo[0] + (i / steps) * (b.hi[0] - b.lo[0]);
    const fy = b.lo[1] + (i / steps) * (b.hi[1] - b.lo[1]);
    for (const [p, q] of [[[fx, b.lo[1], z], [fx, b.hi[1], z]], [[b.lo[0], fy, z], [b.hi[0], fy, z]]]) {
      const a = proj.project(p), c = proj.project(q);
      ctx.beginPath(); ctx.moveTo(...a); ctx.lineTo(...c); ctx.stroke();
    }
  }
}

function drawChain(ctx, proj, frame, layout, colour, width) {
  ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.lineJoin = "round";
  ctx.beginPath();
  for (let k = 0; k < layout.count; k++) {
    const xy = proj.project(pointAt(frame, k, layout.width));
    if (k === 0) ctx.moveTo(...xy); else ctx.lineTo(...xy);
  }
  ctx.stroke();
  ctx.fillStyle = colour;
  for (let k = 0; k < layout.count; k++) {
    const xy = proj.project(pointAt(frame, k, layout.width));
    ctx.beginPath(); ctx.arc(xy[0], xy[1], width + 1.5, 0, 2 * Math.PI); ctx.fill();
  }
}

function tipSigma(std, layout) {
  // The fingertip's spread: the root mean square of its coordinates' standard deviations.
  let sum = 0;
  for (let a = 0; a < layout.width; a++) sum += std[layout.tip * layout.width + a] ** 2;
  return Math.sqrt(sum / layout.width);
}

let tubeBuffer = null;
function tubeCanvas(canvas) {
  if (!tubeBuffer) tubeBuffer = document.createElement("canvas");
  tubeBuffer.width = canvas.width; tubeBuffer.height = canvas.height;
  return tubeBuffer;
}

function settingPlaneOnFloor(layout) {
  // Two setting coordinates that look like x, y positions in the points' frame (the
  // table-top targets of the simulator): the plane is drawn at z = 0 with the setting.
  if (state.model.n_parameters !== 2 || layout.width !== 3) return null;
  const { lower, upper } = state.model.plane, b = state.bounds;
  const overlaps = lower[0] < b.hi[0] && upper[0] > b.lo[0] && lower[1] < b.hi[1] && upper[1] > b.lo[1];
  return overlaps && b.lo[2] <= 0 && b.hi[2] >= 0 ? { lower, upper } : null;
}

function drawSettingPlane(ctx, proj, plane) {
  const { lower, upper } = plane;
  const corners = [[lower[0], lower[1]], [upper[0], lower[1]], [upper[0], upper[1]], [lower[0], upper[1]]];
  ctx.fillStyle = "rgba(52, 152, 219, 0.12)"; ctx.strokeStyle = "#7fb3d5"; ctx.lineWidth = 1;
  ctx.beginPath();
  corners.forEach(([x, y], i) => {
    const xy = proj.project([x, y, 0]);
    if (i === 0) ctx.moveTo(...xy); else ctx.lineTo(...xy);
  });
  ctx.closePath(); ctx.fill(); ctx.stroke();
  ctx.fillStyle = "#555";
  for (const s of state.model.exemplar_settings) {
    const xy = proj.project([s[0], s[1], 0]);
    ctx.fillRect(xy[0] - 1.5, xy[1] - 1.5, 3, 3);
  }
  const p = proj.project([state.movement.setting[0], state.movement.setting[1], 0]);
  drawMarker(ctx, p, "#c0392b", "cross");
  ctx.fillStyle = "#5d8aa8"; ctx.font = "11px sans-serif"; ctx.textAlign = "left";
  const label = proj.project([lower[0], upper[1], 0]);
  ctx.fillText("setting plane, z = 0", label[0] + 4, label[1] - 6);
}

function drawSkeleton() {
  const canvas = $("skeleton");
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const movement = state.movement;
  if (!movement || !state.bounds) return;
  const layout = pointLayout(state.model);
  const plane = settingPlaneOnFloor(layout);
  const proj = projector(canvas, plane);
  if (plane) drawSettingPlane(ctx, proj, plane); else drawFloor(ctx, proj);
  const frames = movement.frames;
  // The +-sigma tube: each path segment as wide as two fingertip standard deviations,
  // drawn opaque off screen and laid on translucently so overlaps do not darken it.
  const tube = tubeCanvas(canvas);
  const tctx = tube.getContext("2d");
  tctx.clearRect(0, 0, tube.width, tube.height);
  tctx.strokeStyle = "#e74c3c"; tctx.lineCap = "round";
  for (let i = 1; i < frames.length; i++) {
    tctx.lineWidth = Math.max(1, 2 * proj.scale * tipSigma(movement.std[i], layout));
    tctx.beginPath();
    tctx.moveTo(...proj.project(pointAt(frames[i - 1], layout.tip, layout.width)));
    tctx.lineTo(...proj.project(pointAt(frames[i], layout.tip, layout.width)));
    tctx.stroke();
  }
  ctx.globalAlpha = 0.22;
  ctx.drawImage(tube, 0, 0);
  ctx.globalAlpha = 1;
  ctx.strokeStyle = "#e74c3c"; ctx.lineWidth = 1.2;
  ctx.beginPath();
  frames.forEach((frame, i) => {
    const xy = proj.project(pointAt(frame, layout.tip, layout.width));
    if (i === 0) ctx.moveTo(...xy); else ctx.lineTo(...xy);
  });
  ctx.stroke();
  if (state.recording && state.recording.frames[0].length === state.model.n_dims) {
    const rec = state.recording.frames;
    const progress = state.frame / Math.max(1, frames.length - 1);
    drawChain(ctx, proj, rec[Math.round(progress * (rec.length - 1))], layout, "#95a5a6", 2);
  }
  drawChain(ctx, proj, frames[state.frame], layout, "#2c3e50", 2.5);
  ctx.fillStyle = "#444"; ctx.font = "11px sans-serif"; ctx.textAlign = "left";
  const names = layout.labels;
  const last = proj.project(pointAt(frames[state.frame], layout.tip, layout.width));
  ctx.fillText(names[layout.tip], last[0] + 8, last[1] - 6);
  if (layout.tip !== 0) {
    const first = proj.project(pointAt(frames[state.frame], 0, layout.width));
    ctx.fillText(names[0], first[0] + 8, first[1] + 12);
  }
}

// ------------------------------------------------------ the fingertip band

function drawBand() {
  const canvas = $("band");
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const movement = state.movement;
  if (!movement) return;
  const layout = pointLayout(state.model);
  const n = movement.frames.length;
  const pad = 30;
  const colours = ["#c0392b", "#27ae60", "#2980b9"];
  const rows = [];
  let lo = Infinity, hi = -Infinity;
  for (let a = 0; a < layout.width; a++) {
    const c = layout.tip * layout.width + a;
    const mean = movement.frames.map((f) => f[c]);
    const sd = movement.std.map((s) => s[c]);
    mean.forEach((m, i) => { lo = Math.min(lo, m - sd[i]); hi = Math.max(hi, m + sd[i]); });
    rows.push({ mean, sd });
  }
  const x = (i) => pad + (i / Math.max(1, n - 1)) * (canvas.width - pad - 8);
  const y = (v) => canvas.height - 18 - ((v - lo) / Math.max(hi - lo, 1e-12)) * (canvas.height - 30);
  rows.forEach(({ mean, sd }, a) => {
    ctx.fillStyle = colours[a] + "33";
    ctx.beginPath();
    mean.forEach((m, i) => (i === 0 ? ctx.moveTo(x(i), y(m + sd[i])) : ctx.lineTo(x(i), y(m + sd[i]))));
    for (let i = n - 1; i >= 0; i--) ctx.lineTo(x(i), y(mean[i] - sd[i]));
    ctx.closePath(); ctx.fill();
    ctx.strokeStyle = colours[a]; ctx.lineWidth = 1.5;
    ctx.beginPath();
    mean.forEach((m, i) => (i === 0 ? ctx.moveTo(x(i), y(m)) : ctx.lineTo(x(i), y(m))));
    ctx.stroke();
    ctx.fillStyle = colours[a]; ctx.font = "11px sans-serif";
    ctx.fillText("xyz"[a], 6, y(mean[0]) + 4);
  });
  ctx.strokeStyle = "#555"; ctx.lineWidth = 1;
  ctx.beginPath(); ctx.moveTo(x(state.frame), 4); ctx.lineTo(x(state.frame), canvas.height - 16);
  ctx.stroke();
  ctx.fillStyle = "#444"; ctx.textAlign = "right";
  ctx.fillText(`${(n / movement.rate).toFixed(2)} s`, canvas.width - 8, canvas.height - 4);
  ctx.textAlign = "left";
  ctx.fillText(`${layout.labels[layout.tip]}: ${lo.toFixed(2)} to ${hi.toFixed(2)}`, pad, canvas.height - 4);
}
