// The console's page: scopes (Debian's dygraphs, served by the console itself), the operator's
// controls and the run's metrics. window.rigmpcConsole exposes what the browser test reads.
#include "console_page.hpp"

namespace rigmpc {

const char* ConsolePageHtml() noexcept {
  return R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>rigmpc console</title>
<link rel="stylesheet" href="/dygraph.min.css">
<script src="/dygraph.min.js"></script>
<style>
 body { font: 14px system-ui, sans-serif; margin: 12px; color: #222; }
 header { display: flex; gap: 18px; align-items: baseline; flex-wrap: wrap; }
 h1 { font-size: 18px; margin: 0; }
 .badge { padding: 2px 8px; border-radius: 4px; background: #ddd; }
 .badge.running { background: #c8efc8; } .badge.bridging { background: #ffe9a8; }
 .badge.stopping, .badge.stopped { background: #f6c0c0; }
 main { display: grid; grid-template-columns: 1fr 300px; gap: 16px; margin-top: 10px; }
 .scope { height: 190px; margin-bottom: 8px; }
 fieldset { margin-bottom: 10px; } input[type=number] { width: 80px; }
 button { margin: 2px; } #stop { background: #c62828; color: #fff; font-size: 18px; width: 100%; padding: 10px; }
 table { border-collapse: collapse; } td, th { border-bottom: 1px solid #ddd; padding: 2px 8px; text-align: right; }
 #message { color: #b00; min-height: 1.2em; }
</style></head><body>
<header><h1 id="title">rigmpc</h1><span id="state" class="badge">connecting</span>
 <span>t <b id="time">-</b> s</span><span>deadline misses <b id="misses">0</b></span>
 <span id="reason"></span></header>
<main><section>
 <div>speed [V]: r, y, y_hat, d_hat</div><div id="speed" class="scope"></div>
 <div>commands [V]: u1, u2, brake</div><div id="commands" class="scope"></div>
 <div>per tick [us]: compute, wake-up lateness</div><div id="timing" class="scope"></div>
 <div id="results" hidden><h2>metrics</h2><table id="metrics"></table>
  <p><a id="log" href="/log.csv">the run log (CSV)</a></p></div>
</section><aside>
 <button id="stop">STOP (safe stop)</button>
 <fieldset><legend>reference</legend>
  <button id="scenario">scenario</button><button id="manual">manual</button> <span id="mode"></span><br>
  <input id="setpoint" type="number" step="0.1" value="0"> V <button id="set">set</button><br>
  <button data-step="-1">-1</button><button data-step="-0.1">-0.1</button>
  <button data-step="0.1">+0.1</button><button data-step="1">+1</button></fieldset>
 <fieldset><legend>brake (manual)</legend>
  <input id="brake" type="number" step="0.1" min="0" value="0"> V <button id="apply-brake">apply</button></fieldset>
 <fieldset><legend>scenario clock</legend><button id="pause">pause</button></fieldset>
 <div id="message"></div>
</aside></main>
<script>
"use strict";
const token = new URLSearchParams(location.search).get("token") || "";
const C = window.rigmpcConsole = { samples: 0, last: null, ended: false, state: null };
const names = ["running", "bridging", "stopping", "stopped"];
const data = { speed: [], commands: [], timing: [] };
const graphs = {};
const labels = { speed: ["t", "r", "y", "y_hat", "d_hat"], commands: ["t", "u1", "u2", "brake"],
                 timing: ["t", "compute", "lateness"] };
if (window.Dygraph) for (const k of Object.keys(data))
  graphs[k] = new Dygraph(document.getElementById(k), [[0].concat(labels[k].slice(1).map(() => null))],
                          { labels: labels[k], legend: "always", connectSeparatedPoints: false });
else document.getElementById("speed").textContent = "no chart library (install libjs-dygraphs)";
let dirty = false;
function add(s) {
  data.speed.push([s.t, s.r, s.y, s.yh, s.d]);
  data.commands.push([s.t, s.u1, s.u2, s.b]);
  data.timing.push([s.t, s.c, s.l]);
  for (const k of Object.keys(data)) while (data[k].length && data[k][0][0] < s.t - 10) data[k].shift();
  C.samples++; C.last = s; dirty = true;
}
function draw() {
  if (dirty && C.last) {
    for (const k of Object.keys(graphs)) graphs[k].updateOptions({ file: data[k] });
    const s = C.last, name = names[s.s] || "?";
    document.getElementById("time").textContent = s.t.toFixed(2);
    document.getElementById("misses").textContent = s.m;
    const badge = document.getElementById("state");
    badge.textContent = name; badge.className = "badge " + name;
    dirty = false;
  }
  requestAnimationFrame(draw);
}
requestAnimationFrame(draw);
function showMetrics(end) {
  C.ended = true;
  document.getElementById("reason").textContent = "stopped: " + end.stop_reason;
  const badge = document.getElementById("state");
  badge.textContent = "ended"; badge.className = "badge stopped";
  const m = end.metrics, t = document.getElementById("metrics");
  if (m) {
    const rows = [["steady RMS(y - r) [V]", m.rms_error_steady], ["TV(u) [V/s]", m.u_tv_per_s],
                  ["motor-2 share (steady)", m.motor2_share_steady]];
    for (const s of m.steps || []) rows.push(["step " + s.from + " -> " + s.to + " settling [s]", s.settling_s]);
    for (const b of m.brakes || []) rows.push(["brake at " + b.t + " s recovery [s]", b.recovery_s]);
    for (const s of m.sines || []) rows.push(["sine gain [dB] / phase [deg]", s.gain_db.toFixed(2) + " / " + s.phase_deg.toFixed(1)]);
    t.innerHTML = rows.map(r => "<tr><th>" + r[0] + "</th><td>" +
      (typeof r[1] === "number" ? r[1].toPrecision(4) : (r[1] === null ? "-" : r[1])) + "</td></tr>").join("");
  }
  document.getElementById("results").hidden = false;
}
const events = new EventSource("/api/stream" + (token ? "?token=" + encodeURIComponent(token) : ""));
events.addEventListener("tick", e => { for (const s of JSON.parse(e.data)) add(s); });
events.addEventListener("end", e => { showMetrics(JSON.parse(e.data)); events.close(); });
async function post(path, body) {
  const r = await fetch(path, { method: "POST", headers: { "Content-Type": "application/json", "X-Rigmpc-Token": token },
                                body: JSON.stringify(body) });
  const msg = document.getElementById("message");
  msg.textContent = r.ok ? "" : path + ": " + ((await r.json()).error || r.status);
  refresh();
  return r.ok;
}
async function refresh() {
  const r = await fetch("/api/state" + (token ? "?token=" + encodeURIComponent(token) : ""));
  if (!r.ok) return;
  const s = C.state = await r.json();
  document.getElementById("title").textContent = "rigmpc: " + s.title;
  document.getElementById("mode").textContent = s.manual ? "manual " + s.setpoint + " V" : "scenario";
  document.getElementById("pause").textContent = s.paused ? "resume" : "pause";
  document.getElementById("log").hidden = !s.log;
  for (const id of ["scenario", "manual", "set", "apply-brake", "pause"]) document.getElementById(id).disabled = !s.operator_input;
}
setInterval(refresh, 1000); refresh();
const setpoint = document.getElementById("setpoint");
document.getElementById("set").onclick = async () => {
  if (await post("/api/setpoint", { r: Number(setpoint.value) })) await post("/api/mode", { manual: true });
};
for (const b of document.querySelectorAll("[data-step]")) b.onclick = () => {
  setpoint.value = (Number(setpoint.value) + Number(b.dataset.step)).toFixed(2);
  document.getElementById("set").onclick();
};
document.getElementById("manual").onclick = () => post("/api/mode", { manual: true });
document.getElementById("scenario").onclick = () => post("/api/mode", { manual: false });
document.getElementById("apply-brake").onclick = () => post("/api/brake", { brake: Number(document.getElementById("brake").value) });
document.getElementById("pause").onclick = () => post("/api/pause", { paused: !(C.state && C.state.paused) });
document.getElementById("stop").onclick = () => post("/api/stop", {});
</script></body></html>
)HTML";
}

}  // namespace rigmpc
