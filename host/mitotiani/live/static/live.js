// The live operator page: draws what the host pushes over the websocket and sends the
// operator's stop and resume requests back. The host's frames are the truth: a robot shows
// as stopped only once the host says it holds it. window.live is the page's state (tests
// read it, and each robot's data-x/data-y in the workspace).
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const TRAIL_S = 3.0;               // trail length [s]
const EVENTS_SHOWN = 50;
const MAX_CHART_POINTS = 2000;
const live = window.live = { connected: false, run: null, frame: null, errors: [], events: [] };
const $ = (id) => document.getElementById(id);
let socket = null, retryMs = 250, robots = [];

function svg(tag, attrs, parent) {
  const el = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs || {})) el.setAttribute(k, v);
  if (parent) parent.appendChild(el);
  return el;
}
const fmt = (v, digits, unit) => (v === null || v === undefined) ? "–" : v.toFixed(digits) + (unit || "");

// ------------------------------------------------------------------ connection
function connect() {
  const scheme = location.protocol === "https:" ? "wss://" : "ws://";
  socket = new WebSocket(scheme + location.host + location.pathname + "ws");
  socket.onopen = () => { retryMs = 250; setConnected(true); };
  socket.onmessage = (e) => receive(JSON.parse(e.data));
  socket.onclose = () => {                  // the host restarted or went away: try again
    setConnected(false);
    setTimeout(connect, retryMs);
    retryMs = Math.min(retryMs * 2, 2000);
  };
}

function setConnected(up) {
  live.connected = up;
  const el = $("connection");
  el.textContent = up ? "connected" : "disconnected: reconnecting…";
  el.className = up ? "up" : "down";
}

function send(type, robot) {
  if (!socket || socket.readyState !== WebSocket.OPEN) {
    $("hold-note").textContent = "NOT CONNECTED: the request cannot reach the host";
    return;
  }
  socket.send(JSON.stringify({ type: type, robot: robot === undefined ? null : robot }));
}

function receive(msg) {
  if (msg.type === "run") startRun(msg);
  else if (msg.type === "frame") drawFrame(msg);
  else if (msg.type === "events") addEvents(msg.events);
}

// ------------------------------------------------------------------ a run starts
function startRun(run) {
  const sameRun = live.run && live.run.id === run.id;
  live.run = run;
  const count = run.count > 1 ? ` (${run.index + 1}/${run.count})` : "";
  $("run").textContent = `run ${run.name}${count}, ${run.robots.length} robots` +
    (run.ended ? ", ended" : "");
  if (sameRun) return;                      // only the end of the same run
  live.frame = null; live.errors = run.errors || []; live.events = [];
  $("events").textContent = "";
  const [w, h] = run.workspace_m, ws = $("workspace");
  ws.setAttribute("viewBox", `${-w / 2 - 0.05} ${-h / 2 - 0.05} ${w + 0.1} ${h + 0.1}`);
  const floor = $("floor");
  for (const [k, v] of Object.entries({ x: -w / 2, y: -h / 2, width: w, height: h })) floor.setAttribute(k, v);
  $("trails").textContent = ""; $("robots-layer").textContent = "";
  const body = document.querySelector("#robots tbody");
  body.textContent = "";
  robots = run.robots.map((name, i) => makeRobot(name, i, run.robots.length, body));
  $("converge-line").setAttribute("x1", 600 * run.converge_s / run.duration_s);
  $("converge-line").setAttribute("x2", 600 * run.converge_s / run.duration_s);
  $("error-tmax").textContent = run.duration_s + " s";
  drawErrors();
}

function makeRobot(name, i, n, tbody) {
  const color = `hsl(${Math.round(360 * i / n)}, 70%, 45%)`;
  const trail = svg("polyline", { class: "trail", stroke: color }, $("trails"));
  const g = svg("g", { class: "robot", "data-robot": name }, $("robots-layer"));
  const ref = svg("path", { class: "ref", stroke: color, d: "" }, g);
  const bodyDot = svg("circle", { class: "body", r: 0.045, fill: color }, g);
  const heading = svg("line", { class: "heading" }, g);
  const label = svg("text", {}, g);
  label.textContent = name;
  const row = document.createElement("tr");
  row.dataset.robot = name;
  row.innerHTML = "<td><span class=swatch></span></td>" +
    "<td class=err></td><td class=link></td><td class=rtt></td><td class=drops></td>" +
    "<td class=battery></td><td class=marker></td><td><button type=button></button></td>";
  row.firstChild.append(name);              // as text: a name is never markup
  row.querySelector(".swatch").style.background = color;   // CSSOM: allowed by the page's CSP
  const button = row.querySelector("button");
  button.addEventListener("click", () => {
    send(robot.held ? "resume" : "stop", name); button.blur();
  });
  tbody.appendChild(row);
  const robot = { name, g, ref, bodyDot, heading, label, trail, row, button, points: [], held: false };
  return robot;
}

// ------------------------------------------------------------------ each frame
function drawFrame(f) {
  live.frame = f;
  $("clock").textContent = `t = ${f.t.toFixed(2)} s` + (f.stage === 0 ? " (converging)" : "");
  $("clock").dataset.t = f.t;
  $("workspace").dataset.t = f.t;
  let anyHeld = false;
  robots.forEach((r, i) => {
    const x = f.x[i], y = f.y[i], th = f.theta[i], seen = !!f.seen[i];
    r.held = f.held[i]; anyHeld = anyHeld || r.held;
    r.g.dataset.x = x === null ? "" : x;
    r.g.dataset.y = y === null ? "" : y;
    r.g.dataset.seen = seen ? "1" : "0";
    r.g.dataset.held = r.held ? "1" : "0";
    r.g.classList.toggle("held", r.held);
    r.g.classList.toggle("unseen", !seen);
    if (f.xd[i] !== null) {               // y up on the floor, down on the screen
      const rx = f.xd[i], ry = -f.yd[i], s = 0.04;
      r.ref.setAttribute("d", `M${rx - s} ${ry}H${rx + s}M${rx} ${ry - s}V${ry + s}`);
    }
    if (x !== null && y !== null) {
      r.bodyDot.setAttribute("cx", x); r.bodyDot.setAttribute("cy", -y);
      r.heading.setAttribute("x1", x); r.heading.setAttribute("y1", -y);
      r.heading.setAttribute("x2", x + 0.08 * Math.cos(th)); r.heading.setAttribute("y2", -y - 0.08 * Math.sin(th));
      r.label.setAttribute("x", x + 0.06); r.label.setAttribute("y", -y - 0.06);
      r.points.push([f.t, x, -y]);
    }
    while (r.points.length && r.points[0][0] < f.t - TRAIL_S) r.points.shift();
    r.trail.setAttribute("points", r.points.map((p) => p[1] + "," + p[2]).join(" "));
    const cells = r.row.children;
    cells[1].textContent = fmt(f.err[i] === null ? null : 1000 * f.err[i], 0, " mm");
    cells[2].textContent = f.link[i];
    cells[2].className = f.link[i] === "ready" ? "link" : "link bad";
    cells[3].textContent = fmt(f.rtt_ms[i], 0, " ms");
    cells[4].textContent = f.drops[i] === null ? "–" : f.drops[i];
    cells[5].textContent = fmt(f.battery_v[i], 2, " V");
    cells[6].textContent = seen ? "seen" : "LOST";
    cells[6].className = seen ? "marker" : "marker bad";
    r.row.classList.toggle("held", r.held);
    r.button.textContent = r.held ? "resume" : "stop";
  });
  $("hold-note").textContent = anyHeld ? "robots held at zero: RESUME to release" : "";
  const last = live.errors[live.errors.length - 1];
  if (f.formation_err !== null && (!last || f.t > last[0])) {   // after the history sent
    live.errors.push([f.t, f.formation_err]);
    // a long run: keep every other point, so that a redraw stays cheap
    if (live.errors.length > MAX_CHART_POINTS) live.errors = live.errors.filter((_, k) => k % 2 === 0);
    drawErrors();
  }
}

function drawErrors() {
  const run = live.run, e = live.errors;
  if (!run) return;
  if (!e.length) { $("error-line").setAttribute("points", ""); $("error-max").textContent = ""; return; }
  const top = e.reduce((m, p) => Math.max(m, p[1]), 0.01);
  $("error-line").setAttribute("points", e.map((p) =>
    (600 * p[0] / run.duration_s).toFixed(1) + "," + (180 - 170 * p[1] / top).toFixed(1)).join(" "));
  $("error-max").textContent = (1000 * top).toFixed(0) + " mm";
}

function addEvents(events) {
  const list = $("events");
  for (const ev of events) {
    live.events.push(ev);
    const li = document.createElement("li");
    li.className = ev.kind.startsWith("operator") ? "operator" : "";
    li.textContent = `${ev.t.toFixed(2)} s ${ev.robot || "all"} ${ev.kind}` + (ev.detail ? ` (${ev.detail})` : "");
    list.prepend(li);
  }
  while (list.children.length > EVENTS_SHOWN) list.lastChild.remove();
}

// ------------------------------------------------------------------ the operator
$("stop-all").addEventListener("click", (e) => { send("stop"); e.currentTarget.blur(); });
$("resume-all").addEventListener("click", (e) => { send("resume"); e.currentTarget.blur(); });
// Space stops everything, wherever the focus is; it never presses a focused resume button.
window.addEventListener("keydown", (e) => {
  if (e.code === "Space") { e.preventDefault(); if (!e.repeat) send("stop"); }
}, true);
window.addEventListener("keyup", (e) => { if (e.code === "Space") e.preventDefault(); }, true);

connect();
