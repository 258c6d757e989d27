// hexguard's console page: builds a check form, posts it with ?charts=true, and shows the
// verdict, violations, warnings, advice and the server's SVG charts. No framework, no
// other origin: everything comes from this service.
"use strict";

const DOFS = ["surge", "sway", "heave", "roll", "pitch", "yaw"];
const $ = (id) => document.getElementById(id);
const state = { file: null, report: null, charts: [], sort: { key: "start_s", up: true } };

function headers() {
  const t = $("token").value.trim();
  return t ? { Authorization: "Bearer " + t } : {};
}

function text(el, value) {
  el.textContent = value == null ? "" : String(value);
  return el;
}

function make(tag, value) {
  return text(document.createElement(tag), value);
}

async function fill(select, url, keep) {
  try {
    const res = await fetch(url, { headers: headers() });
    if (!res.ok) return showProblem(res.status, await res.json().catch(() => ({})));
    for (const item of await res.json()) {
      const o = make("option", item.name);
      o.value = item.name;
      select.appendChild(o);
    }
  } catch (e) {
    showProblem(0, { title: "The service cannot be reached", detail: String(e) });
  }
  if (keep) select.value = keep;
}

function sinusoidRows() {
  const body = $("sines");
  for (const dof of DOFS) {
    const tr = document.createElement("tr");
    tr.appendChild(make("th", dof));
    for (const what of ["amplitude", "frequency", "phase", "offset"]) {
      const td = document.createElement("td");
      const input = document.createElement("input");
      Object.assign(input, { type: "number", step: "any", id: dof + "-" + what });
      input.setAttribute("aria-label", dof + " " + what);
      td.appendChild(input);
      tr.appendChild(td);
    }
    body.appendChild(tr);
  }
}

/// The sinusoids entered, as an analytic trajectory; null when none is.
function analytic() {
  const a = { duration_s: Number($("duration").value), sample_rate_hz: Number($("rate").value) };
  const soft = Number($("soft-start").value);
  if (soft > 0) a.soft_start = { duration_s: soft };
  let any = false;
  for (const dof of DOFS) {
    const v = (what) => $(dof + "-" + what).value;
    const motion = { sinusoids: [] };
    if (v("amplitude") !== "" && v("frequency") !== "") {
      const s = { amplitude: Number(v("amplitude")), frequency_hz: Number(v("frequency")) };
      if (v("phase") !== "") s.phase = Number(v("phase"));
      motion.sinusoids.push(s);
    }
    if (v("offset") !== "") motion.offset = Number(v("offset"));
    if (motion.sinusoids.length || "offset" in motion) {
      a[dof] = motion;
      any = true;
    }
  }
  return any ? { analytic: a } : null;
}

function form() {
  const fd = new FormData();
  const pasted = $("platform-json").value.trim();
  fd.append("platform", pasted || $("platform").value);
  if (state.file) {
    fd.append("trajectory", state.file, state.file.name);
  } else {
    const a = analytic();
    if (!a) return null;
    fd.append("trajectory", new Blob([JSON.stringify(a)], { type: "application/json" }), "sinusoids.json");
  }
  if ($("payload").value) fd.append("payload", $("payload").value);
  const options = {};
  if ($("axes").value) options.axes = $("axes").value;
  if ($("angle-unit").value) options.angle_unit = $("angle-unit").value;
  if ($("derivative").value) options.derivative_method = $("derivative").value;
  if ($("columns").value.trim()) options.columns = $("columns").value.trim();
  if ($("record").checked) options.record = true;
  fd.append("options", new Blob([JSON.stringify(options)], { type: "application/json" }));
  return fd;
}

async function run(event) {
  event.preventDefault();
  $("error").hidden = true;
  const job = $("as-job").checked;
  const body = job ? jobRequest() : form();
  if (!body) {
    return showProblem(0, { title: "Nothing to check", detail: job ? "a job takes the sinusoid form, not a file"
      : "choose a trajectory file or enter a sinusoid",
      errors: [{ field: "trajectory", reason: job ? "no sinusoid, or a file chosen" : "no file and no sinusoid" }] });
  }
  const button = $("run");
  button.disabled = true;
  text(button, "Checking...");
  try {
    if (job) return await runJob(body);
    const res = await fetch("/v1/check?charts=true", { method: "POST", body, headers: headers() });
    const answer = await res.json().catch(() => ({ title: "Unreadable answer", detail: "HTTP " + res.status }));
    if (res.ok) show(answer);
    else showProblem(res.status, answer);
  } catch (e) {
    showProblem(0, { title: "The service cannot be reached", detail: String(e) });
  } finally {
    button.disabled = false;
    text(button, "Run the check");
  }
}

/// The sinusoid form as the JSON body of a job (POST /v1/checks); null with a file chosen.
function jobRequest() {
  const a = analytic();
  if (state.file || !a) return null;
  const pasted = $("platform-json").value.trim();
  let platform = $("platform").value;
  if (pasted) {
    try { platform = JSON.parse(pasted); } catch (e) { platform = pasted; }
  }
  const trajectory = a;
  if ($("axes").value) trajectory.axes = $("axes").value;
  if ($("angle-unit").value) trajectory.angle_unit = $("angle-unit").value;
  const req = { platform, trajectory, record: $("record").checked };
  if ($("payload").value) req.dynamics = { payload: $("payload").value };
  return req;
}

/// Submit a job and follow it to its end: the bar shows the fraction done (never going
/// back), then the report (or the problem) as a direct check's.
async function runJob(req) {
  const json = Object.assign({ "Content-Type": "application/json" }, headers());
  const res = await fetch("/v1/checks", { method: "POST", body: JSON.stringify(req), headers: json });
  const accepted = await res.json().catch(() => ({ title: "Unreadable answer", detail: "HTTP " + res.status }));
  if (res.status !== 202) return showProblem(res.status, accepted);
  const bar = $("job-progress");
  state.progress = [];
  bar.value = 0;
  $("job").hidden = false;
  for (;;) {
    const r = await fetch("/v1/checks/" + encodeURIComponent(accepted.id), { headers: headers() });
    const s = await r.json().catch(() => ({}));
    if (!r.ok) return showProblem(r.status, s);
    const done = s.state === "done" ? 1 : s.progress ? s.progress.fraction : 0;
    bar.value = Math.max(bar.value, done);
    state.progress.push(bar.value);
    text($("job-state"), "job " + accepted.id + ": " + s.state + " (" + Math.round(100 * bar.value) + " %)");
    if (s.state === "done") return show(s.report);
    if (s.state === "failed" || s.state === "cancelled") {
      return showProblem(s.problem ? s.problem.status : 0, s.problem || { title: "The job was " + s.state });
    }
    await new Promise((ok) => setTimeout(ok, 150));
  }
}

function showProblem(status, p) {
  $("result").hidden = true;
  text($("error-title"), (status ? status + " " : "") + (p.title || "The check was refused"));
  text($("error-detail"), p.detail || "");
  const list = $("error-fields");
  list.replaceChildren();
  for (const e of p.errors || []) {
    const li = document.createElement("li");
    li.appendChild(make("code", e.field));
    li.appendChild(document.createTextNode(": " + e.reason));
    list.appendChild(li);
  }
  $("error").hidden = false;
  $("error").focus?.();
}

function show(r) {
  state.report = r;
  state.charts = r.charts || [];
  const v = $("verdict");
  v.className = "verdict " + r.verdict;
  text(v, r.verdict.toUpperCase());
  text($("summary"), r.summary);
  text($("violation-count"), "(" + r.violation_count + (r.violations_truncated ? ", first " + r.violations.length + " listed" : "") + ")");
  violations();
  const w = $("warnings");
  w.replaceChildren(...(r.warnings || []).map((x) => make("li", x.kind + ": " + x.message)));
  if (!w.children.length) w.appendChild(make("li", "none"));
  text($("advice"), r.advice ? r.advice.summary : "none: the check passed or was not advised");
  const rec = $("record-id");
  rec.hidden = !r.record_id;
  text(rec, r.record_id ? "Recorded as " + r.record_id : "");
  charts();
  $("result").hidden = false;
}

function violations() {
  const { key, up } = state.sort;
  const rows = [...state.report.violations].sort((a, b) => {
    const x = a[key] ?? "", y = b[key] ?? "";
    return (x < y ? -1 : x > y ? 1 : 0) * (up ? 1 : -1);
  });
  const body = document.querySelector("#violations tbody");
  body.replaceChildren();
  for (const v of rows) {
    const tr = document.createElement("tr");
    tr.tabIndex = 0;
    for (const c of [v.kind, v.leg_name || v.leg || "", v.start_s.toFixed(3), v.end_s.toFixed(3),
      num(v.peak) + " " + v.unit, num(v.limit) + " " + v.unit, num(v.excess) + " " + v.unit]) {
      tr.appendChild(make("td", c));
    }
    const pick = () => mark(tr, v.peak_time_s ?? v.start_s);
    tr.addEventListener("click", pick);
    tr.addEventListener("keydown", (e) => {
      if (e.key === "Enter" || e.key === " ") { e.preventDefault(); pick(); }
    });
    body.appendChild(tr);
  }
}

function num(x) {
  return Math.abs(x) >= 1000 ? x.toFixed(0) : Number(x.toPrecision(4)).toString();
}

function charts() {
  const box = $("charts");
  box.replaceChildren();
  for (const c of state.charts) {
    const div = document.createElement("div");
    div.className = "chart";
    div.dataset.kind = c.kind;
    const img = document.createElement("img");
    img.alt = c.title;
    img.src = URL.createObjectURL(new Blob([c.svg], { type: "image/svg+xml" }));
    div.appendChild(img);
    box.appendChild(div);
  }
  if (!state.report.charts) text(box, "none: a job's report comes without charts (GET /v1/checks/{id}?chart=KIND draws one)");
}

/// A vertical line at time `t` on every time panel of every chart.
function mark(row, t) {
  document.querySelectorAll("#violations tr.marked").forEach((r) => r.classList.remove("marked"));
  row.classList.add("marked");
  document.querySelectorAll(".chart .mark").forEach((m) => m.remove());
  document.querySelectorAll(".chart").forEach((div, i) => {
    const c = state.charts[i];
    const img = div.querySelector("img");
    const scale = img.clientWidth / (img.naturalWidth || 1200);
    for (const f of c.frames) {
      if (!f.x_time || f.x[0] > t || f.x[1] < t) continue;
      const px = f.x_px[0] + (t - f.x[0]) / (f.x[1] - f.x[0]) * (f.x_px[1] - f.x_px[0]);
      const m = document.createElement("div");
      m.className = "mark";
      m.dataset.time = t;
      Object.assign(m.style, { left: px * scale + "px", top: Math.min(f.y_px[0], f.y_px[1]) * scale + "px",
        height: Math.abs(f.y_px[0] - f.y_px[1]) * scale + "px" });
      div.appendChild(m);
    }
  });
}

function drop() {
  const zone = $("drop"), input = $("trajectory-file");
  const take = (file) => { state.file = file; text($("file-name"), file ? file.name + " (" + file.size + " bytes)" : ""); };
  input.addEventListener("change", () => take(input.files[0] || null));
  zone.addEventListener("dragover", (e) => { e.preventDefault(); zone.classList.add("over"); });
  zone.addEventListener("dragleave", () => zone.classList.remove("over"));
  zone.addEventListener("drop", (e) => {
    e.preventDefault();
    zone.classList.remove("over");
    if (e.dataTransfer.files.length) take(e.dataTransfer.files[0]);
  });
}

document.addEventListener("DOMContentLoaded", () => {
  sinusoidRows();
  drop();
  $("error").tabIndex = -1;
  fill($("platform"), "/v1/platforms", "flight-simulator");
  fill($("payload"), "/v1/payloads");
  $("check-form").addEventListener("submit", run);
  document.querySelectorAll("#violations th button").forEach((b) => b.addEventListener("click", () => {
    const key = b.dataset.key;
    state.sort = { key, up: state.sort.key === key ? !state.sort.up : true };
    violations();
  }));
});
