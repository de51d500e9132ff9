// EasyREG live view: polls the server's HTTP API (served by `easyreg serve|replay --ui-port`)
// and shows the state, the overlay image, the orthographic views, rolling plots and the event
// log. Plain JS, no build step, no network access beyond the server that served the page.
"use strict";

const POLL_MS = 200;           // /api/state, while connected
const OVERLAY_MS = 100;        // ~10 overlay images a second, each only after the last loaded
const VIEWS_MS = 500;          // ~2 views images a second
const RETRY_MS = 1000;         // after a failure: do not hammer a server that is gone
const REQUEST_TIMEOUT_MS = 3000;
const IMAGE_RETRY_MS = 500;    // after a failed image: 503 until the first frame, so soon again
const IMAGE_TIMEOUT_MS = 4000; // a hung image request would otherwise stop its loop for good
const PLOT_WINDOW_S = 60;
// The plots show the last 60 s; at 45 processed frames a second that is 2,700 points.
const MAX_POINTS = 3000;
const MAX_FPS = 600;
const MAX_EVENTS = 200;

const TOKEN = new URLSearchParams(location.search).get("token");

// Everything the page knows, also the test hooks (tests/browser/test_web_view.py reads them).
const model = {
  state: null,          // "SEARCHING" | "TRACKING" | "LOST", as the server last said
  reason: null,         // the server's reason code, e.g. "paused"
  paused: false,
  points: [],           // /api/state points, oldest first, the last 60 s
  fps: [],
  events: [],           // /api/state events, oldest first, the last MAX_EVENTS
  overlayLoads: 0,      // overlay images loaded so far
  viewsLoads: 0,
  lastRoi: null,        // the parsed body of the last /api/roi response
  lastClick: null,      // {u, v}: the image pixel of the last click on the overlay
  connection: "connecting", // "connecting" | "ok" | "unreachable" | "unauthorized" | "error"
  connectionText: "connecting…",
  info: null,           // /api/info
  latest: null,         // the last /api/state answer
};
window.easyreg = model;

const $ = (id) => document.getElementById(id);

// ---------------------------------------------------------------- HTTP

// Resolves to {status, ok, body} for any HTTP answer; throws when the server cannot be reached
// (network error or timeout). Updates the connection indicator for the failures every request
// can see (unreachable, wrong token); the state poll alone decides that all is well.
async function api(path, options = {}) {
  const headers = new Headers(options.headers || {});
  if (TOKEN) headers.set("Authorization", "Bearer " + TOKEN);
  const controller = new AbortController();
  const timer = setTimeout(() => controller.abort(), REQUEST_TIMEOUT_MS);
  try {
    const response = await fetch(path, { ...options, headers, cache: "no-store", signal: controller.signal });
    const text = await response.text();
    if (response.status === 401) setConnection("unauthorized");
    return { status: response.status, ok: response.ok, body: parseBody(text) };
  } catch (error) {
    setConnection("unreachable");
    throw error;
  } finally {
    clearTimeout(timer);
  }
}

// JSON when it is JSON; error texts (401's body is plain text) become {error: text}.
function parseBody(text) {
  if (!text) return null;
  try {
    return JSON.parse(text);
  } catch {
    return { error: text.trim() };
  }
}

async function postJson(path, body) {
  return api(path, {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify(body),
  });
}

function withToken(url) {
  return TOKEN ? url + (url.includes("?") ? "&" : "?") + "token=" + encodeURIComponent(TOKEN) : url;
}

// ---------------------------------------------------------------- connection

const CONNECTION_TEXT = {
  connecting: "connecting…",
  ok: "live",
  unreachable: "server unreachable",
  unauthorized: "wrong or missing token",
};

// Buttons with a request in flight stay disabled whatever the connection does meanwhile.
const busy = new Set();

function setConnection(kind, text) {
  text = text || CONNECTION_TEXT[kind] || kind;
  if (kind === model.connection && text === model.connectionText && kind !== "connecting") return;
  const wasOk = model.connection === "ok";
  model.connection = kind;
  model.connectionText = text;
  const el = $("connection");
  el.textContent = model.connectionText;
  el.className = "connection " + kind;
  const live = kind === "ok";
  // What is on screen is no longer confirmed by the server: say so rather than look live.
  document.body.classList.toggle("not-live", !live);
  if (!live) $("reason").textContent = "not live: " + model.connectionText;
  for (const button of document.querySelectorAll("button")) button.disabled = !live || busy.has(button);
  $("overlay-placeholder").textContent = live ? "waiting for the first frame…" : model.connectionText;
  if (live && !wasOk) loadInfo();  // a server that came back may be another one (serve vs replay)
}

// ---------------------------------------------------------------- /api/info

let infoLoading = false;

// Fetches /api/info until it answers; called on every (re)connection, one loop at a time.
async function loadInfo() {
  if (infoLoading) return;
  infoLoading = true;
  for (;;) {
    try {
      const r = await api("api/info");
      if (r.ok && r.body) {
        applyInfo(r.body);
        break;
      }
    } catch {
      // unreachable: the indicator says so; try again
    }
    await new Promise((resolve) => setTimeout(resolve, RETRY_MS));
  }
  infoLoading = false;
}

function applyInfo(info) {
  model.info = info;
  const parts = [info.server, info.model && "model " + info.model, info.source].filter(Boolean);
  $("info").textContent = parts.join(" · ");
  $("playback").hidden = !info.playback;
  if (info.image && info.image.width && info.image.height) {
    $("overlay").style.aspectRatio = info.image.width + " / " + info.image.height;
  }
}

// The AHAT image's size, the frame of /api/roi's u, v (the JPEG's own size as a fallback).
function imageSize() {
  const image = model.info && model.info.image;
  if (image && image.width && image.height) return { width: image.width, height: image.height };
  const img = $("overlay");
  return { width: img.naturalWidth || 512, height: img.naturalHeight || 512 };
}

// ---------------------------------------------------------------- /api/state

let since = 0;

async function pollState() {
  try {
    const r = await api("api/state?since=" + since);
    if (r.status === 200 && r.body) {
      setConnection("ok");
      applyStateSafely(r.body);
    } else if (r.status !== 401) {
      setConnection("error", "server error (HTTP " + r.status + ")");
    }
  } catch {
    // unreachable: api() has said so
  }
  setTimeout(pollState, model.connection === "ok" ? POLL_MS : RETRY_MS);
}

// A bug in drawing one answer must not stop the polling.
function applyStateSafely(s) {
  try {
    applyState(s);
  } catch (error) {
    console.error("easyreg: could not show /api/state", error);
  }
}

function applyState(s) {
  const restarted = typeof s.next === "number" && s.next < since;
  if (restarted) {
    // Another server (or the same restarted): its ids began again. Start over from its history.
    model.points = [];
    model.fps = [];
    model.events = [];
    since = 0;
    renderLog();
    schedulePlots();
  } else {
    const added = appendNew(model.points, s.points) + appendNew(model.fps, s.fps);
    const newEvents = appendNew(model.events, s.events);
    if (typeof s.next === "number") since = s.next;
    trimSeries();
    if (added) schedulePlots();
    if (newEvents) renderLog();
  }
  const hadRegion = model.latest && model.latest.region;
  model.latest = s;
  model.state = s.state;
  model.reason = s.reason;
  model.paused = Boolean(s.paused);
  renderState(s);
  renderFigures(s);
  renderControls(s);
  if (hadRegion && !s.region) hideMarker();  // cleared (or reset) from anywhere
}

// Appends the items newer than the list's last one; returns how many.
function appendNew(list, items) {
  if (!Array.isArray(items)) return 0;
  const lastId = list.length ? list[list.length - 1].id : -Infinity;
  let added = 0;
  for (const item of items) {
    if (item && item.id > lastId) {
      list.push(item);
      added++;
    }
  }
  return added;
}

function trimSeries() {
  trimToWindow(model.points, MAX_POINTS);
  trimToWindow(model.fps, MAX_FPS);
  if (model.events.length > MAX_EVENTS) model.events.splice(0, model.events.length - MAX_EVENTS);
}

function trimToWindow(list, maxCount) {
  if (list.length > maxCount) list.splice(0, list.length - maxCount);
  const newest = list.length ? list[list.length - 1].t_s : 0;
  let old = 0;
  while (old < list.length && list[old].t_s < newest - PLOT_WINDOW_S) old++;
  if (old) list.splice(0, old);
}

// ---------------------------------------------------------------- state, figures, controls

const REASON_TEXT = {
  none: "",
  registering: "registering…",
  registration_failed: "registration failed",
  too_few_points: "too few points in view",
  high_rmse: "RMSE too high",
  pose_jump: "pose jumped",
  paused: "paused",
  no_camera: "no camera model",
  few_inliers: "too few inliers",
  ill_conditioned: "pose ill-conditioned",
  low_support: "model covered (low support)",
};

function reasonText(reason) {
  if (!reason) return "";
  return reason in REASON_TEXT ? REASON_TEXT[reason] : String(reason).replace(/_/g, " ");
}

function renderState(s) {
  const el = $("state");
  el.textContent = s.state || "—";
  el.className = "state " + (s.state || "");
  document.title = (s.state ? s.state + " · " : "") + "EasyREG";  // readable from the tab too
  const el2 = $("reason");
  el2.textContent = reasonText(s.reason);
  el2.title = s.reason || "";
}

function fmt(value, digits) {
  return typeof value === "number" && Number.isFinite(value) ? value.toFixed(digits) : "—";
}

// A figure as "value unit", the unit smaller; "—" alone when there is no value.
function setFigure(id, value, unit) {
  const el = $(id);
  if (value === "—") {
    el.textContent = "—";
    return;
  }
  const small = document.createElement("small");
  small.textContent = " " + unit;
  el.replaceChildren(value, small);
}

function renderFigures(s) {
  setFigure("fig-rmse", fmt(s.rmse_mm, 2), "mm");
  setFigure("fig-inliers", fmt(typeof s.inlier_fraction === "number" ? 100 * s.inlier_fraction : null, 0), "%");
  setFigure("fig-latency", fmt(s.latency_ms, 1), "ms");
  const fpsKnown = typeof s.input_fps === "number" || typeof s.processed_fps === "number";
  setFigure("fig-fps", fpsKnown ? fmt(s.input_fps, 0) + " / " + fmt(s.processed_fps, 0) : "—", "fps");
  setFigure("fig-registration", fmt(s.registration_ms, 0), "ms");
  $("fig-frame").textContent = typeof s.frame_sequence === "number" ? String(s.frame_sequence) : "—";
}

function renderControls(s) {
  const pause = $("btn-pause");
  pause.textContent = s.paused ? "Resume" : "Pause";
  pause.classList.toggle("active", Boolean(s.paused));
  const playback = s.playback;
  if (playback) {
    $("btn-play").textContent = playback.playing ? "Pause" : "Play";
    const known = isNum(playback.frame) && isNum(playback.frames);
    $("playback-frame").textContent = known ? "frame " + playback.frame + " / " + playback.frames : "";
  }
}

function showMessage(text, failed) {
  const el = $("message");
  el.textContent = text;
  el.classList.toggle("failed", Boolean(failed));
}

// ---------------------------------------------------------------- commands

// Runs one POST for a button: the button is disabled meanwhile (no double sends) and the
// outcome is said in the message line. Resolves to the api() answer, or null if unreachable.
async function act(button, what, path, body) {
  busy.add(button);
  button.disabled = true;
  try {
    const r = await postJson(path, body);
    if (r.ok) showMessage(what + ": ok");
    else showMessage(what + " refused: " + ((r.body && r.body.error) || "HTTP " + r.status), true);
    return r;
  } catch {
    showMessage(what + " failed: server unreachable", true);
    return null;
  } finally {
    busy.delete(button);
    button.disabled = model.connection !== "ok";
  }
}

function command(button, name) {
  return act(button, name, "api/command", { command: name });
}

function bindControls() {
  const on = (id, handler) => $(id).addEventListener("click", (event) => handler(event.currentTarget));
  on("btn-register", (b) => command(b, "register"));
  on("btn-reset", (b) => command(b, "reset"));
  // One toggle that follows the server's `paused`, not its own clicks.
  on("btn-pause", (b) => command(b, model.paused ? "resume" : "pause"));
  on("btn-snapshot", (b) => command(b, "snapshot"));
  on("btn-play", (b) => {
    const playing = Boolean(model.latest && model.latest.playback && model.latest.playback.playing);
    act(b, playing ? "pause replay" : "play", "api/playback", { action: playing ? "pause" : "play" });
  });
  on("btn-step", (b) => act(b, "step", "api/playback", { action: "step" }));
  on("btn-clear-roi", clearRegion);
  $("overlay").addEventListener("click", setRegionAt);
  const radius = $("radius");
  radius.addEventListener("input", () => {
    $("radius-value").textContent = radius.value + " mm";
  });
}

// ---------------------------------------------------------------- region of interest

// The image pixel under a click: the displayed size may be anything, the API wants the AHAT
// image's pixels (origin top-left). The <img> box is exactly the image (no object-fit).
function pixelAt(img, clientX, clientY) {
  const rect = img.getBoundingClientRect();
  const { width, height } = imageSize();
  const clamp = (x, n) => Math.min(n - 1, Math.max(0, Math.floor(x)));
  return {
    u: clamp(((clientX - rect.left) / rect.width) * width, width),
    v: clamp(((clientY - rect.top) / rect.height) * height, height),
  };
}

async function setRegionAt(event) {
  const { u, v } = pixelAt(event.currentTarget, event.clientX, event.clientY);
  model.lastClick = { u, v };
  const radius = Number($("radius").value);
  showMarker(u, v, "pending");
  roiMessage("setting the region at pixel (" + u + ", " + v + ")…");
  let r = null;
  try {
    r = await postJson("api/roi", { u, v, radius_mm: radius });
  } catch {
    // unreachable
  }
  model.lastRoi = r ? r.body : null;
  if (r && r.ok && r.body && r.body.ok) {
    showMarker(u, v, "ok");
    const c = r.body.center_mm || [];
    roiMessage("Region: " + (r.body.frame || "") + " sphere, r " + fmt(r.body.radius_mm ?? radius, 0) +
      " mm, centre (" + c.map((x) => fmt(x, 0)).join(", ") + ") mm", "ok");
  } else {
    showMarker(u, v, "failed");
    roiMessage("Region not set: " + (r ? (r.body && r.body.error) || "HTTP " + r.status : "server unreachable"), "failed");
  }
}

async function clearRegion() {
  let r = null;
  try {
    r = await postJson("api/roi", { clear: true });
  } catch {
    // unreachable
  }
  model.lastRoi = r ? r.body : null;
  if (r && r.ok) {
    hideMarker();
    roiMessage("Region cleared: the whole scene is registered.");
  } else {
    roiMessage("Clearing failed: " + (r ? (r.body && r.body.error) || "HTTP " + r.status : "server unreachable"), "failed");
  }
}

function roiMessage(text, kind) {
  const el = $("roi-message");
  el.textContent = text;
  el.className = "hint" + (kind ? " " + kind : "");
}

// The marker sits in percent of the image, so it stays on its pixel when the page is resized.
function showMarker(u, v, kind) {
  const { width, height } = imageSize();
  const marker = $("roi-marker");
  marker.style.left = ((u + 0.5) / width) * 100 + "%";
  marker.style.top = ((v + 0.5) / height) * 100 + "%";
  marker.className = "roi-marker " + kind;
  marker.hidden = false;
}

function hideMarker() {
  $("roi-marker").hidden = true;
}

// ---------------------------------------------------------------- images

// Reloads one <img> from `path` every `periodMs`, starting the next request only when the last
// has loaded, so a slow link gets fewer images instead of a queue of them. `n` changes every
// time (and starts from the clock, so a reloaded page never meets its own cache).
function imageLoop(img, path, periodMs, onLoad, onFail) {
  let n = Date.now();
  let started = 0;
  let watchdog = 0;
  let pending = 0;

  const schedule = (delay) => {
    clearTimeout(watchdog);
    clearTimeout(pending);
    pending = setTimeout(next, Math.max(0, delay));
  };
  const next = () => {
    started = performance.now();
    watchdog = setTimeout(() => {
      onFail();
      next();  // a new src cancels the hung request
    }, IMAGE_TIMEOUT_MS);
    img.src = withToken(path + "?n=" + ++n);
  };

  img.addEventListener("load", () => {
    onLoad();
    schedule(periodMs - (performance.now() - started));
  });
  // 503 before the first frame, 401, or the server is gone: the indicator says which.
  img.addEventListener("error", () => {
    onFail();
    schedule(IMAGE_RETRY_MS);
  });
  next();
}

function startImages() {
  const frame = $("overlay-frame");
  imageLoop($("overlay"), "api/overlay.jpg", OVERLAY_MS, () => {
    model.overlayLoads++;
    frame.classList.remove("no-image");
  }, () => frame.classList.add("no-image"));  // never show a frame the server no longer confirms

  const views = $("views");
  imageLoop(views, "api/views.jpg", VIEWS_MS, () => {
    model.viewsLoads++;
    views.classList.remove("no-image");
  }, () => views.classList.add("no-image"));
  frame.classList.add("no-image");
  views.classList.add("no-image");
}

// ---------------------------------------------------------------- event log

function eventName(item) {
  return (item && item.event && item.event.event) || "?";
}

function clock(wallMs) {
  const d = new Date(wallMs);
  const two = (x) => String(x).padStart(2, "0");
  return two(d.getHours()) + ":" + two(d.getMinutes()) + ":" + two(d.getSeconds()) + "." +
    String(d.getMilliseconds()).padStart(3, "0");
}

function vec(values, digits) {
  return Array.isArray(values) ? "(" + values.map((x) => fmt(x, digits)).join(", ") + ")" : "?";
}

// A length given either as a number or as a vector (its norm then).
function magnitude(value) {
  return Array.isArray(value) ? Math.hypot(...value) : value;
}

function describeRegion(ev) {
  const region = ev.region;
  if (!region || !region.shape || region.shape === "none" || region.shape === "clear") return "region cleared";
  const where = (ev.frame || region.frame || "") + " ";
  if (region.shape === "sphere") {
    return where + "sphere r " + fmt(region.radius_mm, 0) + " mm at " + vec(region.center_mm, 0) + " mm";
  }
  if (region.shape === "box" && Array.isArray(region.half_extent_mm)) {
    return where + "box " + region.half_extent_mm.map((h) => fmt(2 * h, 0)).join(" × ") + " mm";
  }
  return where + region.shape;
}

// The key facts of one STATUS event (docs/protocol.md §8), one line.
function describeEvent(ev) {
  switch (ev.event) {
    case "registered":
      return "frame " + ev.frame_sequence + ", " + fmt(ev.registration_ms, 0) + " ms, RMSE " + fmt(ev.rmse_mm, 2) + " mm";
    case "state": {
      const why = ev.reason && ev.reason !== "none" ? " (" + reasonText(ev.reason) + ")" : "";
      const at = ev.frame_sequence ? ", frame " + ev.frame_sequence : "";
      return (ev.from || "?") + " → " + (ev.state || "?") + why + at;
    }
    case "roi_set":
      return describeRegion(ev);
    case "command":
      return String(ev.command);
    case "tool_points":
      return ev.points + " points";
    case "correction_applied":
      return ev.tool_points + " tool points (" + ev.paired + " paired), median " + fmt(ev.median_before_mm, 2) +
        " → " + fmt(ev.median_after_mm, 2) + " mm, shift " + fmt(magnitude(ev.translation_mm), 2) + " mm / " +
        fmt(magnitude(ev.rotation_deg), 2) + "°";
    case "correction_failed":
    case "error":
    case "warning":
      return ev.message || "";
    default:
      return Object.entries(ev).filter(([k]) => k !== "event").map(([k, v]) => k + "=" + JSON.stringify(v)).join(" ");
  }
}

function logLine(item) {
  const ev = item.event || {};
  const name = eventName(item);
  const li = document.createElement("li");
  li.className = "ev-" + name.replace(/[^a-z_]/gi, "");
  li.title = JSON.stringify(ev);  // everything, on hover
  const time = document.createElement("span");
  time.className = "time";
  time.textContent = typeof item.wall_ms === "number" ? clock(item.wall_ms) : fmt(item.t_s, 1) + " s";
  const label = document.createElement("span");
  label.className = "name";
  label.textContent = name;
  li.append(time, label, describeEvent(ev));
  return li;
}

function renderLog() {
  // The 1 Hz reports are already the figures and the plots: the log is for what happened.
  const shown = model.events.filter((item) => eventName(item) !== "status");
  $("log").replaceChildren(...shown.reverse().map(logLine));
}

// ---------------------------------------------------------------- plots

const COLORS = { latency: "#3fb6ff", rmse: "#f778ba", input: "#8b949e", processed: "#2ecc71" };

let plotsScheduled = false;

// Redraws at most once a frame, however many answers came in.
function schedulePlots() {
  if (plotsScheduled) return;
  plotsScheduled = true;
  requestAnimationFrame(() => {
    plotsScheduled = false;
    drawPlots();
  });
}

function drawPlots() {
  const newest = Math.max(lastT(model.points), lastT(model.fps));
  const end = Number.isFinite(newest) ? newest : 0;
  const series = (list, key) => list.map((p) => [p.t_s, p[key]]);
  drawPlot($("plot-latency"), "Latency", "ms", end, [
    { label: "latency", color: COLORS.latency, data: series(model.points, "latency_ms") },
  ]);
  drawPlot($("plot-rmse"), "RMSE", "mm", end, [
    { label: "RMSE", color: COLORS.rmse, data: series(model.points, "rmse_mm") },
  ]);
  drawPlot($("plot-fps"), "Frame rate", "fps", end, [
    { label: "input", color: COLORS.input, data: series(model.fps, "input_fps") },
    { label: "processed", color: COLORS.processed, data: series(model.fps, "processed_fps") },
  ]);
}

function lastT(list) {
  return list.length ? list[list.length - 1].t_s : -Infinity;
}

// 1, 2 or 5 × 10^k: the tick step for about `count` ticks over `range`.
function niceStep(range, count) {
  const raw = range / count;
  const power = Math.pow(10, Math.floor(Math.log10(raw)));
  const mantissa = raw / power;
  return (mantissa <= 1 ? 1 : mantissa <= 2 ? 2 : mantissa <= 5 ? 5 : 10) * power;
}

// Sizes the canvas' backing store to its displayed size (sharp on high-DPI screens).
function prepareCanvas(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const width = canvas.clientWidth;
  const height = canvas.clientHeight;
  if (canvas.width !== Math.round(width * dpr) || canvas.height !== Math.round(height * dpr)) {
    canvas.width = Math.round(width * dpr);
    canvas.height = Math.round(height * dpr);
  }
  const ctx = canvas.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { ctx, width, height };
}

// One rolling plot: time on x (the last PLOT_WINDOW_S seconds up to `end`, in s before the
// newest sample), y from 0 to a round number above the largest value shown. Gaps (null) break
// the line.
function drawPlot(canvas, title, unit, end, series) {
  const { ctx, width, height } = prepareCanvas(canvas);
  if (!width || !height) return;
  const m = { left: 48, right: 10, top: 24, bottom: 26 };
  const plotW = width - m.left - m.right;
  const plotH = height - m.top - m.bottom;
  const start = end - PLOT_WINDOW_S;
  const x = (t) => m.left + ((t - start) / PLOT_WINDOW_S) * plotW;

  let max = 0;
  for (const s of series) for (const [t, v] of s.data) if (t >= start && isNum(v)) max = Math.max(max, v);
  const step = niceStep(max > 0 ? max * 1.1 : 1, 4);
  const top = Math.max(step, Math.ceil((max * 1.1) / step) * step);
  const y = (v) => m.top + plotH - (v / top) * plotH;

  ctx.clearRect(0, 0, width, height);
  ctx.font = "12px system-ui, sans-serif";
  ctx.lineWidth = 1;

  // Axes, grid and their labels.
  ctx.strokeStyle = "#2a313c";
  ctx.fillStyle = "#8b949e";
  ctx.textAlign = "right";
  ctx.textBaseline = "middle";
  for (let v = 0; v <= top + step / 2; v += step) {
    ctx.beginPath();
    ctx.moveTo(m.left, Math.round(y(v)) + 0.5);
    ctx.lineTo(m.left + plotW, Math.round(y(v)) + 0.5);
    ctx.stroke();
    ctx.fillText(formatTick(v, step), m.left - 6, y(v));
  }
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  for (let ago = PLOT_WINDOW_S; ago >= 0; ago -= 15) {
    const px = x(end - ago);
    ctx.beginPath();
    ctx.moveTo(Math.round(px) + 0.5, m.top);
    ctx.lineTo(Math.round(px) + 0.5, m.top + plotH);
    ctx.stroke();
    ctx.fillText(ago === 0 ? "0 s" : "−" + ago, px, m.top + plotH + 6);
  }

  // Title with its unit, and the legend.
  ctx.textAlign = "left";
  ctx.textBaseline = "alphabetic";
  ctx.fillStyle = "#e6edf3";
  ctx.font = "600 13px system-ui, sans-serif";
  ctx.fillText(title + " (" + unit + ")", m.left, 15);
  ctx.font = "12px system-ui, sans-serif";
  drawLegend(ctx, series, m.left + ctx.measureText(title + " (" + unit + ")").width + 16, width - m.right);

  const anyData = series.some((s) => s.data.some(([t, v]) => t >= start && isNum(v)));
  if (!anyData) {
    ctx.fillStyle = "#8b949e";
    ctx.textAlign = "center";
    ctx.fillText("no data yet", m.left + plotW / 2, m.top + plotH / 2);
    return;
  }

  ctx.save();
  ctx.beginPath();
  ctx.rect(m.left, m.top, plotW, plotH);
  ctx.clip();
  for (const s of series) drawLine(ctx, s, start, x, y);
  ctx.restore();
}

// Right-aligned on the title's line; on a plot too narrow for both, in its top-right corner.
function drawLegend(ctx, series, titleEnd, right) {
  ctx.font = "12px system-ui, sans-serif";
  const labels = series.map((s) => "■ " + s.label);
  const width = labels.reduce((sum, label) => sum + ctx.measureText(label).width + 12, -12);
  const baseline = right - width >= titleEnd ? 15 : 38;
  let x = right;
  ctx.textAlign = "right";
  for (let i = series.length - 1; i >= 0; i--) {
    ctx.fillStyle = series[i].color;
    ctx.fillText(labels[i], x, baseline);
    x -= ctx.measureText(labels[i]).width + 12;
  }
}

function isNum(v) {
  return typeof v === "number" && Number.isFinite(v);
}

function formatTick(v, step) {
  return step < 1 ? v.toFixed(Math.ceil(-Math.log10(step))) : String(Math.round(v));
}

// The series as a line broken at missing values; a lone value between gaps as a dot, so it
// does not vanish.
function drawLine(ctx, s, start, x, y) {
  ctx.strokeStyle = s.color;
  ctx.fillStyle = s.color;
  ctx.lineWidth = 1.5;
  let run = [];
  const flush = () => {
    if (run.length === 1) {
      ctx.fillRect(run[0][0] - 1.5, run[0][1] - 1.5, 3, 3);
    } else if (run.length > 1) {
      ctx.beginPath();
      ctx.moveTo(run[0][0], run[0][1]);
      for (const [px, py] of run.slice(1)) ctx.lineTo(px, py);
      ctx.stroke();
    }
    run = [];
  };
  for (const [t, v] of s.data) {
    if (t < start - 1) continue;  // a little before the window, so the line enters from its edge
    if (isNum(v)) run.push([x(t), y(v)]);
    else flush();
  }
  flush();
}

// ---------------------------------------------------------------- start

function start() {
  bindControls();
  setConnection("connecting");
  startImages();
  pollState();  // its first answer loads /api/info too
  new ResizeObserver(schedulePlots).observe($("plot-latency"));
  schedulePlots();
}

// app.js is inserted by index.html's script and may run before the body is parsed.
if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start, { once: true });
else start();
