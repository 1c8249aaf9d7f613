// The scene viewer of sscl-grasp: the observed cloud, each grasp's gripper boxes, the support plane.
// Plain Canvas 2D, no library and no network beyond this service: it reads viewer.json beside the
// page (GET /scenes/{id}/viewer.json, same origin, so the browser's credentials go with it).
"use strict";

const canvas = document.getElementById("view");
const context = canvas.getContext("2d");
const info = document.getElementById("info");
const status = document.getElementById("status");
const drawnCount = document.getElementById("drawn-count");
const instanceFilter = document.getElementById("instance");
const scoreFilter = document.getElementById("min-score");
const scoreLabel = document.getElementById("min-score-value");
const colourMode = document.getElementById("colour-by");
// Box edges as corner-index pairs; corners are ordered by their (x, y, z) sign bits, as the service writes them.
const EDGES = [];
for (let a = 0; a < 8; a++) for (let b = a + 1; b < 8; b++) if ([1, 2, 4].includes(a ^ b)) EDGES.push([a, b]);

let scene = null;
let heights = null; // per point, above the support plane (for uncoloured clouds)
const camera = { yaw: 0, pitch: 0, distance: 1, target: [0, 0, 1], pan: [0, 0], focal: 1 };
let drawnGrasps = []; // [{grasp, x, y}] of the last frame, for picking

function hsv(h, s, v) {
  const i = Math.floor(h * 6), f = h * 6 - i, p = v * (1 - s), q = v * (1 - f * s), t = v * (1 - (1 - f) * s);
  const [r, g, b] = [[v, t, p], [q, v, p], [p, v, t], [p, q, v], [t, p, v], [v, p, q]][i % 6];
  return `rgb(${Math.round(255 * r)},${Math.round(255 * g)},${Math.round(255 * b)})`;
}
const instanceColour = (id) => hsv((id * 0.618034) % 1, 0.9, 1);
const scoreColour = (score) => hsv(0.33 * Math.max(0, Math.min(1, score)), 0.9, 1);

// Camera frame (x right, y down, z forward) -> view space: orbit about the target, then step back.
function toView(p) {
  const x = p[0] - camera.target[0], y = p[1] - camera.target[1], z = p[2] - camera.target[2];
  const cy = Math.cos(camera.yaw), sy = Math.sin(camera.yaw), cp = Math.cos(camera.pitch), sp = Math.sin(camera.pitch);
  const x1 = cy * x - sy * z, z1 = sy * x + cy * z;
  const y2 = cp * y - sp * z1, z2 = sp * y + cp * z1;
  return [x1 + camera.pan[0], y2 + camera.pan[1], z2 + camera.distance];
}

function toScreen(p) {
  const v = toView(p);
  if (v[2] <= 0.01) return null;
  return [canvas.width / 2 + (camera.focal * v[0]) / v[2], canvas.height / 2 + (camera.focal * v[1]) / v[2], v[2]];
}

function visibleGrasps() {
  const instance = instanceFilter.value, minimum = parseFloat(scoreFilter.value);
  return scene.grasps.filter((g) => g.score >= minimum && (instance === "all" || g.instance_id === parseInt(instance, 10)));
}

function drawPoints() {
  const points = scene.points, count = points.length / 3, projected = [];
  for (let i = 0; i < count; i++) {
    const s = toScreen([points[3 * i], points[3 * i + 1], points[3 * i + 2]]);
    if (s) projected.push([s[0], s[1], s[2], i]);
  }
  projected.sort((a, b) => b[2] - a[2]); // far first
  const size = Math.max(1.5, Math.min(4, canvas.width / 500));
  for (const [x, y, , i] of projected) {
    if (scene.colors) {
      context.fillStyle = `rgb(${scene.colors[3 * i]},${scene.colors[3 * i + 1]},${scene.colors[3 * i + 2]})`;
    } else {
      context.fillStyle = hsv(0.66 * (1 - Math.max(0, Math.min(1, heights[i] / 0.3))), 0.8, 0.9); // blue low, red high
    }
    context.fillRect(x - size / 2, y - size / 2, size, size);
  }
}

function drawPlane() {
  const plane = scene.support_plane;
  if (!plane || plane.source === "none") return;
  const n = plane.normal, c = scene.centroid;
  const along = c[0] * n[0] + c[1] * n[1] + c[2] * n[2] - plane.offset;
  const centre = [c[0] - along * n[0], c[1] - along * n[1], c[2] - along * n[2]];
  const seed = Math.abs(n[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
  const u = normalize(cross(n, seed)), w = cross(n, u), half = 0.35;
  const corners = [[1, 1], [1, -1], [-1, -1], [-1, 1]].map(([a, b]) => toScreen([0, 1, 2].map((k) => centre[k] + half * (a * u[k] + b * w[k]))));
  if (corners.some((s) => !s)) return;
  context.fillStyle = "rgba(120, 170, 255, 0.12)";
  context.strokeStyle = "rgba(120, 170, 255, 0.8)";
  context.beginPath();
  corners.forEach(([x, y], k) => (k ? context.lineTo(x, y) : context.moveTo(x, y)));
  context.closePath();
  context.fill();
  context.stroke();
}

function drawGrasps() {
  drawnGrasps = [];
  const grasps = visibleGrasps().slice().reverse(); // best drawn last, on top
  for (const grasp of grasps) {
    const colour = colourMode.value === "score" ? scoreColour(grasp.score) : instanceColour(grasp.instance_id);
    context.strokeStyle = colour;
    context.lineWidth = 2;
    let drawn = false;
    for (const box of grasp.boxes) {
      const screen = box.map(toScreen);
      if (screen.some((s) => !s)) continue;
      context.beginPath();
      for (const [a, b] of EDGES) {
        context.moveTo(screen[a][0], screen[a][1]);
        context.lineTo(screen[b][0], screen[b][1]);
      }
      context.stroke();
      drawn = true;
    }
    const centre = toScreen(grasp.translation);
    if (drawn && centre) drawnGrasps.push({ grasp, x: centre[0], y: centre[1] });
  }
  drawnCount.textContent = String(drawnGrasps.length);
  canvas.dataset.drawnGrasps = String(drawnGrasps.length);
}

function render() {
  if (!scene) return;
  context.fillStyle = "#15171c";
  context.fillRect(0, 0, canvas.width, canvas.height);
  drawPlane();
  drawPoints();
  drawGrasps();
  status.textContent = scene.grasps.length ? "" : "no grasps in this scene";
}

const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const normalize = (v) => { const l = Math.hypot(...v) || 1; return v.map((x) => x / l); };
const fixed = (values, digits = 3) => "[" + values.map((v) => v.toFixed(digits)).join(", ") + "]";

function showGrasp(grasp) {
  const base = grasp.translation_base
    ? `base t = ${fixed(grasp.translation_base)}<br>base R = ${grasp.rotation_base.map((r) => fixed(r)).join("<br>&nbsp;&nbsp;&nbsp;&nbsp;&nbsp;&nbsp;&nbsp;")}`
    : "base pose: the request sent no camera_pose";
  info.innerHTML =
    `<b>grasp ${grasp.index}</b> (instance ${grasp.instance_id})<br>score ${grasp.score.toFixed(3)}` +
    `<br>collision-free p ${grasp.collision_free_probability.toFixed(3)}<br>width ${(1000 * grasp.width).toFixed(1)} mm` +
    `<br>camera t = ${fixed(grasp.translation)}<br>${base}`;
}

function resize() {
  canvas.width = canvas.clientWidth;
  canvas.height = canvas.clientHeight;
  camera.focal = 0.9 * Math.max(canvas.width, canvas.height);
  render();
}

function start(data) {
  scene = data;
  const count = data.points.length / 3, centroid = [0, 0, 0];
  for (let i = 0; i < count; i++) for (let k = 0; k < 3; k++) centroid[k] += data.points[3 * i + k] / count;
  scene.centroid = centroid;
  camera.target = centroid;
  camera.distance = Math.hypot(...centroid); // start at the sensor, looking at the scene's centre
  const plane = data.support_plane;
  heights = new Float32Array(count);
  for (let i = 0; i < count; i++) {
    const p = [data.points[3 * i], data.points[3 * i + 1], data.points[3 * i + 2]];
    heights[i] = plane && plane.source !== "none" ? p[0] * plane.normal[0] + p[1] * plane.normal[1] + p[2] * plane.normal[2] - plane.offset : centroid[2] - p[2];
  }
  for (const id of data.instances) {
    const option = document.createElement("option");
    option.value = String(id);
    option.textContent = `instance ${id}`;
    instanceFilter.appendChild(option);
  }
  document.getElementById("summary").textContent =
    `${data.point_count} of ${data.observed_points} points, ${data.grasps.length} grasps, support: ${plane ? plane.source : "none"}`;
  resize();
}

let drag = null;
canvas.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey, moved: false }; });
window.addEventListener("mouseup", (e) => {
  if (drag && !drag.moved) {
    const box = canvas.getBoundingClientRect(), x = e.clientX - box.left, y = e.clientY - box.top;
    let best = null, nearest = 12;
    for (const d of drawnGrasps) { const r = Math.hypot(d.x - x, d.y - y); if (r < nearest) { nearest = r; best = d.grasp; } }
    if (best) showGrasp(best);
  }
  drag = null;
});
window.addEventListener("mousemove", (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  if (Math.abs(dx) + Math.abs(dy) > 2) drag.moved = true;
  drag.x = e.clientX;
  drag.y = e.clientY;
  if (drag.pan) {
    camera.pan[0] += (dx * camera.distance) / camera.focal;
    camera.pan[1] += (dy * camera.distance) / camera.focal;
  } else {
    camera.yaw += dx * 0.01;
    camera.pitch = Math.max(-1.5, Math.min(1.5, camera.pitch - dy * 0.01));
  }
  render();
});
canvas.addEventListener("wheel", (e) => { e.preventDefault(); camera.distance = Math.max(0.05, camera.distance * Math.exp(e.deltaY * 0.001)); render(); }, { passive: false });
canvas.addEventListener("contextmenu", (e) => e.preventDefault());
for (const control of [instanceFilter, colourMode]) control.addEventListener("change", render);
scoreFilter.addEventListener("input", () => { scoreLabel.textContent = parseFloat(scoreFilter.value).toFixed(2); render(); });
window.addEventListener("resize", resize);

// Built from origin + path: a page opened with user:token@ in its address must not fetch with credentials in the URL.
fetch(new URL("viewer.json", window.location.origin + window.location.pathname), { credentials: "same-origin" })
  .then((response) => {
    if (!response.ok) throw new Error(`viewer.json: HTTP ${response.status}`);
    return response.json();
  })
  .then(start)
  .catch((error) => { status.textContent = String(error); });
