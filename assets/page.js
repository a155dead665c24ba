// The page of head-impact: a form for POST /impact, the force history plot drawn by the
// service (Accept: image/svg+xml), the summary and severity figures, a sweep tab
// (POST /impact/sweep) and a root-locus tab (POST /root-locus). No external resources.
"use strict";

const $ = (id) => document.getElementById(id);

// Fields a sweep can vary, with their units (SI) and a sensible default range.
const SWEEPABLE = [
  ["contact.gamma", "1", [0.2, 1]],
  ["contact.tau_eps", "s", null],
  ["contact.e0", "N/m", null],
  ["contact.e_inf", "N/m", null],
  ["contact.radius", "m", null],
  ["impactor.velocity", "m/s", [1, 5]],
  ["impactor.radius", "m", null],
  ["impactor.thickness", "m", null],
  ["impactor.density", "kg/m³", null],
  ["impactor.youngs_modulus", "Pa", null],
  ["impactor.poisson_ratio", "1", [0.1, 0.45]],
  ["head.velocity", "m/s", [0, 2]],
  ["head.radius", "m", null],
  ["head.thickness", "m", null],
  ["head.density", "kg/m³", null],
  ["head.youngs_modulus", "Pa", null],
  ["head.poisson_ratio", "1", [0.1, 0.45]],
  ["head_mass", "kg", null],
];

// --- numbers -------------------------------------------------------------------------------

/** `value` to `digits` significant digits, trailing zeros dropped. */
function significant(value, digits = 5) {
  if (value === 0 || !Number.isFinite(value)) return String(value);
  const text = Number(value.toPrecision(digits));
  const magnitude = Math.abs(text);
  return magnitude >= 1e-4 && magnitude < 1e6 ? String(text) : text.toExponential().replace("e+", "e");
}

const PREFIXES = {
  s: [[1e-9, "ns"], [1e-6, "µs"], [1e-3, "ms"], [1, "s"]],
  N: [[1, "N"], [1e3, "kN"], [1e6, "MN"]],
  Pa: [[1, "Pa"], [1e3, "kPa"], [1e6, "MPa"], [1e9, "GPa"]],
};

/** `value` (in `unit`) with a unit prefix that puts it between 1 and 1000. */
function withUnit(value, unit) {
  if (value === null || value === undefined) return "none";
  const scales = PREFIXES[unit];
  if (!scales) return `${significant(value)} ${unit}`.trim();
  let [factor, symbol] = scales[0];
  for (const [f, s] of scales) if (Math.abs(value) >= f) [factor, symbol] = [f, s];
  return `${significant(value / factor)} ${symbol}`;
}

/** Shows `value` in cell `id`, the exact number in `data-value` (read by the browser test). */
function show(id, value, unit) {
  const cell = $(id);
  cell.textContent = withUnit(value, unit);
  cell.dataset.value = value === null ? "null" : String(value);
  cell.dataset.unit = unit;
}

// --- requests ------------------------------------------------------------------------------

/** A number when the text is one, else the text itself (the service names the field). */
function parsed(text) {
  const trimmed = text.trim();
  const number = Number(trimmed);
  return trimmed !== "" && Number.isFinite(number) ? number : trimmed;
}

/** Sets `value` at the dotted `path` of `target`. */
function setPath(target, path, value) {
  const keys = path.split(".");
  let node = target;
  for (const key of keys.slice(0, -1)) node = node[key] ??= {};
  node[keys[keys.length - 1]] = value;
}

/** The POST /impact body of the scenario form; empty fields are left out. */
function scenarioRequest() {
  const body = {};
  for (const input of $("scenario").querySelectorAll("input[name]")) {
    if (input.value.trim() !== "") setPath(body, input.name, parsed(input.value));
  }
  return body;
}

async function post(path, body, accept) {
  const response = await fetch(path, {
    method: "POST",
    headers: { "content-type": "application/json", accept },
    body: JSON.stringify(body),
  });
  return { response, text: await response.text() };
}

// --- problems ------------------------------------------------------------------------------

function clearProblems(box, forms) {
  box.hidden = true;
  box.textContent = "";
  for (const form of forms) {
    for (const p of form.querySelectorAll(".field-error")) p.remove();
    for (const input of form.querySelectorAll("[aria-invalid]")) {
      input.removeAttribute("aria-invalid");
      input.removeAttribute("aria-describedby");
    }
  }
}

/**
 * Shows an RFC 9457 problem: each `errors[].field` (a JSON path, after removing `prefix`)
 * next to the input of that name in `forms`, the rest in `box`.
 */
function showProblem(text, box, forms, prefix = "") {
  let problem;
  try {
    problem = JSON.parse(text);
  } catch {
    problem = { title: "Unexpected answer", detail: text, errors: [] };
  }
  const loose = [];
  let first = null;
  for (const error of problem.errors ?? []) {
    const field = error.field.startsWith(prefix) ? error.field.slice(prefix.length) : error.field;
    const input = forms.map((f) => f.querySelector(`[name="${CSS.escape(field)}"]`)).find(Boolean);
    if (!input) {
      loose.push(`${error.field}: ${error.message}`);
      continue;
    }
    const message = document.createElement("p");
    message.className = "field-error";
    message.id = `error-${field}`;
    message.textContent = error.message;
    input.closest(".field").append(message);
    input.setAttribute("aria-invalid", "true");
    input.setAttribute("aria-describedby", message.id);
    first ??= input;
  }
  const heading = document.createElement("strong");
  heading.textContent = problem.title ?? "Problem";
  box.append(heading, document.createTextNode(`: ${problem.detail ?? ""}`));
  if (loose.length) {
    const list = document.createElement("ul");
    for (const line of loose) {
      const item = document.createElement("li");
      item.textContent = line;
      list.append(item);
    }
    box.append(list);
  }
  box.hidden = false;
  if (first) first.focus();
}

/** Puts the service's SVG into `container`, labelled for assistive technology. */
function showSvg(container, svgText, label) {
  container.innerHTML = svgText;
  const svg = container.querySelector("svg");
  if (svg) {
    svg.setAttribute("role", "img");
    svg.setAttribute("aria-label", label);
  }
  container.removeAttribute("aria-busy");
}

// --- the impact ----------------------------------------------------------------------------

let lastBody = null;
let lastJson = null;

function showAnswer(answer) {
  show("peak-force", answer.peak_force, "N");
  show("time-of-peak", answer.time_of_peak, "s");
  show("contact-duration", answer.contact_duration, "s");
  show("impulse", answer.impulse, "N s");
  const severity = answer.severity;
  const criteria = severity.rigid_head_acceleration;
  show("head-mass", severity.head_mass, "kg");
  show("peak-pressure", severity.peak_contact_pressure, "Pa");
  show("peak-acceleration", criteria.peak_acceleration.value, "g");
  show("hic15", criteria.hic15.value, "");
  show("hic36", criteria.hic36.value, "");
  show("gsi", criteria.gsi, "");
  if (criteria.clip_3ms) {
    show("clip", criteria.clip_3ms.continuous, "g");
  } else {
    $("clip").textContent = "none (the pulse is shorter than 3 ms)";
    $("clip").dataset.value = "null";
  }
  show("velocity-change", severity.head_velocity_change, "m/s");
  $("antipode").textContent = `${withUnit(severity.antipode_arrival.longitudinal, "s")}, ${withUnit(severity.antipode_arrival.transverse, "s")}`;
  const rows = $("risk").tBodies[0];
  rows.replaceChildren();
  for (const curve of criteria.risk) {
    for (const p of curve.probabilities) {
      const row = rows.insertRow();
      row.insertCell().textContent = curve.name;
      row.insertCell().textContent = p.level;
      row.insertCell().textContent = significant(p.probability, 3);
    }
  }
}

async function solve() {
  const form = $("scenario");
  const box = $("form-problem");
  clearProblems(box, [form]);
  document.body.dataset.state = "busy";
  $("status").textContent = "Computing…";
  const body = scenarioRequest();
  $("request-body").textContent = JSON.stringify(body);
  try {
    const { response, text } = await post("/impact", body, "application/json");
    if (!response.ok) {
      showProblem(text, box, [form]);
      const before = lastJson ? "; the figures below are those of the last valid request" : "";
      $("status").textContent = `The service answered ${response.status}${before}.`;
      document.body.dataset.state = "problem";
      return;
    }
    lastBody = body;
    lastJson = text;
    showAnswer(JSON.parse(text));
    $("download-json").disabled = false;
    $("download-csv").disabled = false;
    // The plot is drawn from the cached answer: no second solve.
    const plot = await post("/impact", body, "image/svg+xml");
    showSvg($("force-plot"), plot.text, "Contact force against time, peak and contact end marked");
    $("status").textContent = `Done (${response.headers.get("cache-status") ?? ""}).`;
    document.body.dataset.state = "done";
  } catch (error) {
    $("status").textContent = `The service could not be reached: ${error}`;
    document.body.dataset.state = "problem";
  }
}

function download(name, type, text) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const link = document.createElement("a");
  link.href = url;
  link.download = name;
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

// --- sweep ---------------------------------------------------------------------------------

function sweepUnit() {
  const entry = SWEEPABLE.find(([name]) => name === $("sweep-parameter").value);
  return entry ? entry[1] : "";
}

function onSweepParameter() {
  const [name, unit, range] = SWEEPABLE.find(([n]) => n === $("sweep-parameter").value);
  $("sweep-unit-min").textContent = unit;
  $("sweep-unit-max").textContent = unit;
  const current = Number($(name).value);
  const [min, max] = range ?? [current * 0.5, current * 1.5];
  $("range.min").value = significant(min, 4);
  $("range.max").value = significant(max, 4);
}

async function sweep(event) {
  event.preventDefault();
  const forms = [$("scenario"), $("sweep-form")];
  const box = $("sweep-problem");
  clearProblems(box, forms);
  const range = {};
  for (const name of ["min", "max", "points"]) range[name] = parsed($(`range.${name}`).value);
  range.scale = $("range.scale").value;
  const body = { base: scenarioRequest(), parameter: $("sweep-parameter").value, range };
  $("sweep-status").textContent = "Computing…";
  const { response, text } = await post("/impact/sweep", body, "application/json");
  if (!response.ok) {
    showProblem(text, box, forms, "base.");
    $("sweep-status").textContent = `The service answered ${response.status}.`;
    return;
  }
  const answer = JSON.parse(text);
  const rows = $("sweep-table").tBodies[0];
  rows.replaceChildren();
  const unit = sweepUnit() === "1" ? "" : sweepUnit();
  for (const point of answer.points) {
    const row = rows.insertRow();
    row.insertCell().textContent = `${significant(point.value, 6)} ${unit}`.trim();
    if (point.result) {
      row.insertCell().textContent = withUnit(point.result.peak_force, "N");
      row.insertCell().textContent = withUnit(point.result.contact_duration, "s");
      row.insertCell().textContent = withUnit(point.result.impulse, "N s");
    } else {
      const cell = row.insertCell();
      cell.colSpan = 3;
      cell.textContent = (point.problem.errors ?? []).map((e) => e.message).join("; ") || point.problem.detail;
    }
  }
  $("sweep-table").hidden = false;
  const plot = await post("/impact/sweep", body, "image/svg+xml");
  if (plot.response.ok) showSvg($("sweep-plot"), plot.text, `Contact force for each value of ${body.parameter}`);
  $("sweep-status").textContent = "Done.";
}

// --- root locus ----------------------------------------------------------------------------

async function locus(event) {
  event.preventDefault();
  const forms = [$("scenario"), $("locus-form")];
  const box = $("locus-problem");
  clearProblems(box, forms);
  const { head, impactor, contact } = scenarioRequest();
  if (contact) delete contact.tau_eps; // swept
  const tau = {};
  for (const name of ["min", "max", "points"]) tau[name] = parsed($(`tau_eps.${name}`).value);
  const body = { scenario: { head, impactor, contact }, tau_eps: tau };
  $("locus-status").textContent = "Computing…";
  const { response, text } = await post("/root-locus", body, "application/json");
  if (!response.ok) {
    showProblem(text, box, forms, "scenario.");
    $("locus-status").textContent = `The service answered ${response.status}.`;
    return;
  }
  const answer = JSON.parse(text);
  const intervals = answer.aperiodic_intervals;
  $("locus-intervals").textContent = intervals.length
    ? `Aperiodic (no pole oscillates) for τε in ${intervals.map((i) => `[${withUnit(i.from, "s")}, ${withUnit(i.to, "s")}]`).join(", ")}.`
    : "No aperiodic interval in this range: a pole pair oscillates at every τε.";
  const plot = await post("/root-locus", body, "image/svg+xml");
  if (plot.response.ok) showSvg($("locus-plot"), plot.text, "Poles in the complex plane as the relaxation time varies");
  $("locus-status").textContent = "Done.";
}

// --- tabs (WAI-ARIA tabs pattern: arrows, Home and End move between tabs) -----------------

function selectTab(tab) {
  for (const other of document.querySelectorAll('[role="tab"]')) {
    const selected = other === tab;
    other.setAttribute("aria-selected", String(selected));
    other.tabIndex = selected ? 0 : -1;
    $(other.getAttribute("aria-controls")).hidden = !selected;
  }
  tab.focus();
}

function onTabKey(event) {
  const tabs = [...document.querySelectorAll('[role="tab"]')];
  const at = tabs.indexOf(event.target);
  const next = { ArrowRight: at + 1, ArrowLeft: at - 1, Home: 0, End: tabs.length - 1 }[event.key];
  if (next === undefined) return;
  event.preventDefault();
  selectTab(tabs[(next + tabs.length) % tabs.length]);
}

// --- start ---------------------------------------------------------------------------------

document.addEventListener("DOMContentLoaded", () => {
  for (const [name] of SWEEPABLE) $("sweep-parameter").add(new Option(name, name));
  $("sweep-parameter").addEventListener("change", onSweepParameter);
  onSweepParameter();
  $("scenario").addEventListener("submit", (event) => {
    event.preventDefault();
    solve();
  });
  $("sweep-form").addEventListener("submit", sweep);
  $("locus-form").addEventListener("submit", locus);
  for (const tab of document.querySelectorAll('[role="tab"]')) {
    tab.addEventListener("click", () => selectTab(tab));
    tab.addEventListener("keydown", onTabKey);
  }
  $("download-json").addEventListener("click", () => download("impact.json", "application/json", lastJson));
  $("download-csv").addEventListener("click", async () => {
    const { text } = await post("/impact", lastBody, "text/csv");
    download("impact.csv", "text/csv", text);
  });
  solve();
});
