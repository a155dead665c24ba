// The page of head-impact: a form for POST /impact, built from the service's OpenAPI document
// (GET /openapi.json: the numeric fields of ImpactRequest, their units, the example request as
// defaults), a switch between its two models, the force history plot drawn by the service
// (Accept: image/svg+xml), the summary and severity figures with the answer's warnings, a sweep
// tab (POST /impact/sweep, its parameters from the same document), a root-locus tab
// (POST /root-locus) and a fit tab (POST /fit). No external resources.
"use strict";

const $ = (id) => document.getElementById(id);

// The models of POST /impact ("model"): the schema of their bodies in the document (a field of
// the head or the impactor belongs to the models whose body schema declares it), the top-level
// fields only they take, what their answer covers, their default root-locus range of tau_eps
// (s) and their example request (shells: the document's ImpactRequest example).
const MODELS = {
  shells: {
    body: "ShellParameters",
    only: ["head_mass"],
    scope: "Shock stage: microseconds, the contact domains; not a whole-impact HIC. "
      + "The two shells answer the shock interaction only, so the severity figures describe that stage.",
    locus: [1e-8, 1e-3],
    example: null,
  },
  rigid: {
    body: "RigidBodyParameters",
    only: [],
    scope: "Whole impact: rigid bodies, milliseconds. "
      + "Head and impactor as rigid masses with the same contact law, from first touch to separation.",
    locus: [1e-6, 1e-1],
    example: {
      head: { mass: 4.5, velocity: 0.0 },
      impactor: { mass: 5.0, velocity: 5.0 },
      contact: { radius: 0.03, e0: 400000.0, e_inf: 800000.0, gamma: 0.5, tau_eps: 0.001 },
    },
  },
};

/** The model of the form: "shells" or "rigid". */
let model = "shells";

// Sweep ranges that say more than 0.5x to 1.5x the current value.
const SWEEP_RANGES = {
  "contact.gamma": [0.2, 1],
  "impactor.velocity": [1, 5],
  "head.velocity": [0, 2],
  "impactor.poisson_ratio": [0.1, 0.45],
  "head.poisson_ratio": [0.1, 0.45],
};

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

// --- the contract (GET /openapi.json) --------------------------------------------------------

// The request fields of the form, built from the document: path (the input's name and id,
// as in the service's error field paths) -> { unit, schema, optional, models }; `models` is the
// set of the models that take the field.
const FIELDS = new Map();

// The sweepable fields of the document (SweepOverRange.parameter), less the output grid.
let SWEEPABLE = [];

/** Why the document could not be used, in words that follow "GET /openapi.json, and ". */
class ContractError extends Error {}

const SUPERSCRIPTS = { "0": "⁰", "1": "¹", "2": "²", "3": "³", "4": "⁴", "5": "⁵", "6": "⁶", "7": "⁷", "8": "⁸", "9": "⁹", "-": "⁻" };
const SYMBOLS = { tau_eps: "τε", tau_sigma: "τσ", E_inf: "E∞", gamma: "γ", rho: "ρ", nu: "ν", zeta: "ζ", xi: "ξ" };

/** The unit of a field: the text of the first parenthesis of its description, "1" if dimensionless. */
function unitOf(description = "") {
  const match = /\(([^)]*)\)/.exec(description);
  if (!match) return "";
  const unit = match[1].split(/[;,]/)[0].trim();
  return unit.replace(/\^(-?\d+)/g, (_, power) => [...power].map((c) => SUPERSCRIPTS[c]).join(""));
}

/**
 * A short label from a description: its first clause (up to ", in ", ", dimensionless", any
 * comma or "("), less a qualifier (" of the ...", " along ...", " from ...", " as ...") that
 * follows at least two words, symbols in Greek: "Relaxed stiffness E0 of the contact, in
 * newtons per metre (N/m)" -> "Relaxed stiffness E0". The whole description is the title.
 */
function labelOf(description, path) {
  const text = (description ?? "").replace(/\s+/g, " ").trim();
  const cut = Math.min(...[",", "(", ". "].map((s) => text.indexOf(s)).filter((i) => i >= 0), text.length);
  let label = text.slice(0, cut).trim();
  const qualifier = / (of the|along|from|as) /g;
  for (let match; (match = qualifier.exec(label)); ) {
    if (label.slice(0, match.index).split(" ").length >= 2) {
      label = label.slice(0, match.index);
      break;
    }
  }
  return (label || path).replace(/\b(tau_eps|tau_sigma|E_inf|gamma|rho|nu|zeta|xi)\b/g, (word) => SYMBOLS[word]);
}

/** The schema a "#/components/schemas/..." reference names, its own keys kept over the target's. */
function resolve(doc, schema) {
  while (schema && schema.$ref) {
    const { $ref, ...own } = schema;
    const target = $ref.replace(/^#\//, "").split("/").reduce((node, key) => node?.[key], doc);
    if (!target) throw new ContractError(`it has an unresolved reference ${$ref}`);
    schema = { ...target, ...own };
  }
  return schema;
}

/**
 * The alternatives of a schema (oneOf / anyOf, flattened; allOf merged), null ones left out,
 * each as [schema, models]: a reference to a model's body schema narrows `models` to that model.
 */
function variants(doc, schema, models) {
  const name = schema?.$ref?.split("/").pop();
  const own = Object.keys(MODELS).filter((m) => MODELS[m].body === name);
  if (own.length) models = new Set(own.filter((m) => models.has(m)));
  schema = resolve(doc, schema);
  const alternatives = schema.oneOf ?? schema.anyOf;
  if (alternatives) return alternatives.flatMap((s) => variants(doc, s, models));
  if (schema.allOf) return [[Object.assign({}, ...schema.allOf.map((s) => resolve(doc, s)), schema), models]];
  return schema.type === "null" ? [] : [[schema, models]];
}

function types(schema) {
  return [].concat(schema.type ?? []);
}

/** Every numeric leaf of `schema`, depth first in document order, into FIELDS. */
function collectFields(doc, schema, prefix, optional, models) {
  for (const [variant, within] of variants(doc, schema, models)) {
    if (variant.properties) {
      const required = variant.required ?? [];
      for (const [name, property] of Object.entries(variant.properties)) {
        const path = prefix ? `${prefix}.${name}` : name;
        // A top-level field that some models alone take.
        const only = prefix ? [] : Object.keys(MODELS).filter((m) => MODELS[m].only.includes(name));
        const taking = only.length ? new Set(only.filter((m) => within.has(m))) : within;
        collectFields(doc, property, path, optional || !required.includes(name), taking);
      }
    } else if (types(variant).some((t) => t === "number" || t === "integer")) {
      const known = FIELDS.get(prefix);
      if (known) {
        for (const m of within) known.models.add(m);
        continue;
      }
      FIELDS.set(prefix, {
        schema: variant,
        unit: unitOf(variant.description),
        optional: optional || types(variant).includes("null"),
        models: new Set(within),
      });
    }
  }
}

/** `value` as the text of an input: exact, 6.5e9 rather than 6500000000. */
function inputText(value) {
  const magnitude = Math.abs(value);
  return magnitude !== 0 && (magnitude >= 1e5 || magnitude < 1e-3)
    ? value.toExponential().replace("e+", "e")
    : String(value);
}

/**
 * The default of a field: its value in the document's example request, else (a required field)
 * its own example, else (an optional one) its example when the description gives it as the
 * default, else nothing (the field is left out and the service's default applies).
 */
function defaultOf(path, field, example) {
  const value = path.split(".").reduce((node, key) => node?.[key], example);
  if (typeof value === "number") return value;
  const own = field.schema.example;
  if (typeof own !== "number") return null;
  if (!field.optional) return own;
  const stated = /\bDefault:?\s+(-?[0-9][0-9.eE+-]*[0-9])/.exec(field.schema.description ?? "");
  return stated && Number(stated[1]) === own ? own : null;
}

/** One labelled input for the field at `path` (its value is set by `useModel`). */
function fieldElement(path, field) {
  const description = (field.schema.description ?? "").replace(/\s+/g, " ").trim();
  const wrapper = document.createElement("div");
  wrapper.className = "field";
  const label = document.createElement("label");
  label.htmlFor = path;
  label.append(`${labelOf(description, path)} `);
  const unit = document.createElement("span");
  unit.className = "unit";
  unit.textContent = field.unit;
  label.append(unit);
  const input = document.createElement("input");
  input.id = path;
  input.name = path;
  input.inputMode = types(field.schema).includes("integer") ? "numeric" : "decimal";
  input.autocomplete = "off";
  input.spellcheck = false;
  input.title = description;
  if (field.optional) input.placeholder = "optional";
  wrapper.append(label, input);
  return wrapper;
}

/** Builds the scenario form and the sweep's parameter list from the OpenAPI document. */
function buildForm(doc) {
  const schemas = doc.components?.schemas ?? {};
  const request = schemas.ImpactRequest;
  if (!request?.properties) throw new ContractError("it has no ImpactRequest schema");
  FIELDS.clear();
  collectFields(doc, request, "", false, new Set(Object.keys(MODELS)));
  if (FIELDS.size === 0) throw new ContractError("its ImpactRequest has no numeric field");
  MODELS.shells.example = request.example ?? {};
  const fieldsets = [...$("scenario").querySelectorAll("fieldset[data-fields]")];
  const fieldsetOf = (path) => {
    const top = path.split(".")[0];
    return fieldsets.find((f) => f.dataset.fields.split(/\s+/).includes(top))
      ?? fieldsets.find((f) => f.dataset.fields === "*");
  };
  for (const fieldset of fieldsets) fieldset.querySelectorAll(".field").forEach((f) => f.remove());
  for (const [path, field] of FIELDS) fieldsetOf(path).append(fieldElement(path, field));

  const parameter = schemas.SweepOverRange?.properties?.parameter ?? {};
  // The fields a sweep can vary, less the output grid (its samples and end change no force).
  SWEEPABLE = (parameter.enum ?? []).filter((name) => !name.startsWith("output."));
  const preferred = [schemas.SweepRequest?.example?.parameter, parameter.example].find((p) => SWEEPABLE.includes(p));
  $("sweep-parameter").dataset.preferred = preferred ?? "";
  useModel(model, exampleValues(model));
  $("scenario").removeAttribute("aria-busy");
}

// --- the model switch ----------------------------------------------------------------------

// The model-dependent inputs (the scenario's fields and the root-locus range) as each model
// had them when the form last left it: model -> { id: text }.
const SAVED = {};

const LOCUS_INPUTS = ["tau_eps.min", "tau_eps.max"];

/** The field at `path` belongs to the form's model. */
function inModel(path) {
  return FIELDS.get(path)?.models.has(model) ?? true;
}

/** The texts of the model-dependent inputs for `name`'s example. */
function exampleValues(name) {
  const values = {};
  for (const [path, field] of FIELDS) {
    if (!field.models.has(name)) continue;
    const value = defaultOf(path, field, MODELS[name].example);
    values[path] = value === null ? "" : inputText(value);
  }
  MODELS[name].locus.forEach((value, i) => (values[LOCUS_INPUTS[i]] = inputText(value)));
  return values;
}

/** Shows the form of model `name` with `values`: its fields, its sweep list and its words. */
function useModel(name, values) {
  model = name;
  document.body.dataset.model = name;
  for (const radio of document.querySelectorAll('#model-switch input[type="radio"]')) radio.checked = radio.value === name;
  for (const [path, field] of FIELDS) {
    const input = $(path);
    input.closest(".field").hidden = !field.models.has(name);
    input.value = values[path] ?? "";
  }
  for (const id of LOCUS_INPUTS) $(id).value = values[id] ?? $(id).value;
  const select = $("sweep-parameter");
  const chosen = select.value;
  const listed = SWEEPABLE.filter(inModel);
  select.replaceChildren(...listed.map((path) => new Option(path, path)));
  const preferred = [chosen, select.dataset.preferred].find((p) => listed.includes(p));
  if (preferred) select.value = preferred;
  onSweepParameter();
}

/** The radio buttons: keeps the values of the model left, shows the other's and computes it. */
function onModel(event) {
  const next = event.target.value;
  if (next === model || !MODELS[next]) return;
  const saved = {};
  for (const [path] of FIELDS) if (inModel(path)) saved[path] = $(path).value;
  for (const id of LOCUS_INPUTS) saved[id] = $(id).value;
  SAVED[model] = saved;
  for (const [box, form] of [["form-problem", "scenario"], ["sweep-problem", "sweep-form"],
    ["locus-problem", "locus-form"], ["fit-problem", "fit-form"]]) clearProblems($(box), [$(form)]);
  useModel(next, SAVED[next] ?? exampleValues(next));
  solve();
}

async function loadContract() {
  let response;
  try {
    response = await fetch("/openapi.json", { headers: { accept: "application/json" } });
  } catch (error) {
    throw new ContractError(`the service could not be reached (${error.message})`);
  }
  if (!response.ok) throw new ContractError(`it answered ${response.status}`);
  let doc;
  try {
    doc = await response.json();
  } catch {
    throw new ContractError("its answer is not JSON");
  }
  buildForm(doc);
}

/** The form cannot be built: say so in its problem box, and offer nothing to submit. */
function contractMissing(error) {
  const box = $("form-problem");
  box.replaceChildren();
  const heading = document.createElement("strong");
  heading.textContent = "The form could not be built";
  const reason = error instanceof ContractError ? error.message : `reading it failed (${error})`;
  box.append(heading, `: its fields are read from the service's OpenAPI document, GET /openapi.json, and ${reason}. Reload the page to try again; the API is described at /docs.`);
  box.hidden = false;
  $("scenario").querySelector(".bodies").hidden = true;
  $("model-switch").hidden = true;
  $("scenario").removeAttribute("aria-busy");
  for (const button of document.querySelectorAll('button[type="submit"]')) button.disabled = true;
  $("status").textContent = "No form: the OpenAPI document could not be read.";
  document.body.dataset.state = "problem";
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

/** The POST /impact body of the scenario form: its model and fields; empty fields are left out. */
function scenarioRequest() {
  const body = { model };
  for (const [path, field] of FIELDS) {
    const input = $(path);
    if (field.models.has(model) && input.value.trim() !== "") setPath(body, path, parsed(input.value));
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
    (input.closest(".field") ?? input.parentElement).append(message);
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
// The number of the latest solve: an answer to an earlier one (the model switched meanwhile)
// is not shown.
let solves = 0;

/** A probability as text: 3 significant digits, "< 1e-6" below 1e-6. */
function probabilityText(p) {
  return p < 1e-6 ? "< 1e-6" : significant(p, 3);
}

/** The answer's warnings, in words, under the severity figures. */
function showWarnings(warnings) {
  const list = $("warnings");
  list.replaceChildren(...warnings.map((w) => {
    const item = document.createElement("li");
    item.dataset.code = w.code;
    if (w.field) item.dataset.field = w.field;
    item.title = w.field ? `${w.code} (${w.field})` : w.code;
    item.textContent = w.message;
    return item;
  }));
  $("warnings-box").hidden = warnings.length === 0;
}

function showAnswer(answer, name) {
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
  const antipode = severity.antipode_arrival;
  $("antipode").closest("tr").hidden = !antipode;
  $("antipode").textContent = antipode
    ? `${withUnit(antipode.longitudinal, "s")}, ${withUnit(antipode.transverse, "s")}` : "";
  $("model-scope").textContent = MODELS[name].scope;
  showWarnings(answer.warnings ?? []);
  const rows = $("risk").tBodies[0];
  rows.replaceChildren();
  for (const curve of criteria.risk) {
    for (const p of curve.probabilities) {
      const row = rows.insertRow();
      row.insertCell().textContent = curve.name;
      row.insertCell().textContent = p.level;
      const cell = row.insertCell();
      cell.textContent = probabilityText(p.probability);
      cell.dataset.value = String(p.probability);
    }
  }
  // The rigid bodies' own figures.
  const rigid = "reduced_mass" in answer.derived;
  $("separation").hidden = !rigid;
  $("derived-rigid").hidden = !rigid;
  if (!rigid) return;
  const separation = answer.separation;
  show("restitution", separation?.restitution ?? null, "");
  show("head-velocity-after", separation?.head_velocity ?? null, "m/s");
  show("impactor-velocity-after", separation?.impactor_velocity ?? null, "m/s");
  if (!separation) {
    for (const id of ["restitution", "head-velocity-after", "impactor-velocity-after"]) {
      $(id).textContent = "none (the contact does not end within the horizon)";
    }
  }
  show("reduced-mass", answer.derived.reduced_mass, "kg");
  show("relaxed-frequency", answer.derived.relaxed_frequency, "rad/s");
  show("unrelaxed-frequency", answer.derived.unrelaxed_frequency, "rad/s");
  show("tau-sigma", answer.derived.tau_sigma, "s");
}

async function solve() {
  const form = $("scenario");
  const box = $("form-problem");
  clearProblems(box, [form]);
  document.body.dataset.state = "busy";
  $("status").textContent = "Computing…";
  const body = scenarioRequest();
  const ticket = ++solves;
  $("request-body").textContent = JSON.stringify(body);
  try {
    const { response, text } = await post("/impact", body, "application/json");
    if (ticket !== solves) return;
    if (!response.ok) {
      showProblem(text, box, [form]);
      const before = lastJson ? "; the figures below are those of the last valid request" : "";
      $("status").textContent = `The service answered ${response.status}${before}.`;
      document.body.dataset.state = "problem";
      return;
    }
    lastBody = body;
    lastJson = text;
    showAnswer(JSON.parse(text), body.model);
    $("download-json").disabled = false;
    $("download-csv").disabled = false;
    // The plot is drawn from the cached answer: no second solve.
    const plot = await post("/impact", body, "image/svg+xml");
    if (ticket !== solves) return;
    showSvg($("force-plot"), plot.text, "Contact force against time, peak and contact end marked");
    $("status").textContent = `Done (${response.headers.get("cache-status") ?? ""}).`;
    document.body.dataset.state = "done";
  } catch (error) {
    if (ticket !== solves) return;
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
  return FIELDS.get($("sweep-parameter").value)?.unit ?? "";
}

/** 0.5x to 1.5x the current value `x`, kept inside the field's bounds. */
function defaultRange(x, schema) {
  if (!Number.isFinite(x)) return [null, null];
  let [low, high] = x === 0 ? [0, 1] : [0.5 * x, 1.5 * x].sort((a, b) => a - b);
  if (schema.maximum !== undefined) high = Math.min(high, schema.maximum);
  if (schema.exclusiveMaximum !== undefined && high >= schema.exclusiveMaximum) high = (x + schema.exclusiveMaximum) / 2;
  if (schema.minimum !== undefined) low = Math.max(low, schema.minimum);
  if (schema.exclusiveMinimum !== undefined && low <= schema.exclusiveMinimum) low = (x + schema.exclusiveMinimum) / 2;
  return [low, high];
}

function onSweepParameter() {
  const name = $("sweep-parameter").value;
  const unit = sweepUnit();
  $("sweep-unit-min").textContent = unit;
  $("sweep-unit-max").textContent = unit;
  const input = $(name);
  const current = input && input.value.trim() !== "" ? Number(input.value) : NaN;
  const [min, max] = SWEEP_RANGES[name] ?? defaultRange(current, FIELDS.get(name)?.schema ?? {});
  $("range.min").value = min === null ? "" : significant(min, 4);
  $("range.max").value = max === null ? "" : significant(max, 4);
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
  const body = { scenario: { model, head, impactor, contact }, tau_eps: tau };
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

// --- fit -----------------------------------------------------------------------------------

const FIT_UNITS = { radius: "m", e0: "N/m", e_inf: "N/m", gamma: "", tau_eps: "s" };

// The fitted curve over the data, drawn here (POST /fit answers JSON only). The markup holds
// numbers and fixed words only; the HTML parser gives <svg> its namespace.
function fitPlot(time, data, fitted) {
  const [width, height, pad] = [640, 320, 48];
  const tMax = Math.max(...time) || 1;
  const fMin = Math.min(0, ...data, ...fitted);
  const fMax = Math.max(...data, ...fitted) || 1;
  const x = (t) => (pad + ((width - 2 * pad) * t) / tMax).toFixed(2);
  const y = (f) => (height - pad - ((height - 2 * pad) * (f - fMin)) / (fMax - fMin)).toFixed(2);
  const dots = time.map((t, i) => `<circle class="measured" cx="${x(t)}" cy="${y(data[i])}" r="2.5" fill="none" stroke="#888"/>`);
  const line = time.map((t, i) => `${x(t)},${y(fitted[i])}`).join(" ");
  $("fit-plot").innerHTML = `<svg viewBox="0 0 ${width} ${height}" role="img" aria-label="Measured force (dots) and the fitted model (line)">
<line x1="${pad}" y1="${y(fMin)}" x2="${width - pad}" y2="${y(fMin)}" stroke="currentColor"/>
<line x1="${pad}" y1="${y(fMin)}" x2="${pad}" y2="${pad}" stroke="currentColor"/>
<text x="${width / 2}" y="${height - 10}" text-anchor="middle">time (s), 0 to ${significant(tMax, 3)}</text>
<text x="8" y="${pad - 12}">force (N), up to ${significant(fMax, 3)}</text>
${dots.join("\n")}
<polyline class="fitted" points="${line}" fill="none" stroke="#c0392b" stroke-width="2"/></svg>`;
}

function fitExample() {
  if (!lastJson) return;
  const history = JSON.parse(lastJson).history;
  const rows = history.time.map((t, i) => `${t},${history.force[i]}`);
  $("measured.csv").value = ["time,force", ...rows].join("\n") + "\n";
}

async function fit(event) {
  event.preventDefault();
  const forms = [$("scenario"), $("fit-form")];
  const box = $("fit-problem");
  clearProblems(box, forms);
  const fields = [...document.querySelectorAll('#fit-form input[name="fit"]:checked')].map((i) => i.value);
  const { head, impactor, contact, head_mass } = scenarioRequest();
  const body = { model, head, impactor, contact, fit: fields, measured: { csv: $("measured.csv").value } };
  if (head_mass !== undefined) body.head_mass = head_mass;
  $("fit-status").textContent = "Fitting…";
  const { response, text } = await post("/fit", body, "application/json");
  if (!response.ok) {
    showProblem(text, box, forms);
    $("fit-status").textContent = `The service answered ${response.status}.`;
    return;
  }
  const answer = JSON.parse(text);
  const rows = $("fit-table").tBodies[0];
  rows.replaceChildren();
  for (const p of answer.parameters) {
    const unit = FIT_UNITS[p.name] ?? "";
    const row = rows.insertRow();
    row.insertCell().textContent = `contact.${p.name}`;
    row.insertCell().textContent = withUnit(p.value, unit);
    row.insertCell().textContent = p.standard_error === null ? "–" : withUnit(p.standard_error, unit);
    row.insertCell().textContent = p.interval_95 === null
      ? "–" : `[${withUnit(p.interval_95[0], unit)}, ${withUnit(p.interval_95[1], unit)}]`;
    row.insertCell().textContent = p.identifiable ? "yes" : "no";
  }
  $("fit-table").hidden = false;
  $("fit-statistics").textContent = `${answer.converged ? "Converged" : "Not converged"} (${answer.termination}) after ${answer.iterations} iterations; residual RMS ${withUnit(answer.residual_rms, "N")}, R² ${significant(answer.r_squared, 6)}.`;
  const history = answer.fitted.history;
  const data = $("measured.csv").value.trim().split(/\r?\n/).slice(1).map((line) => Number(line.split(",")[1]));
  fitPlot(history.time, data, history.force);
  $("fit-status").textContent = "Done.";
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

document.addEventListener("DOMContentLoaded", async () => {
  $("sweep-parameter").addEventListener("change", onSweepParameter);
  for (const radio of document.querySelectorAll('#model-switch input[type="radio"]')) {
    radio.addEventListener("change", onModel);
  }
  $("scenario").addEventListener("submit", (event) => {
    event.preventDefault();
    solve();
  });
  $("sweep-form").addEventListener("submit", sweep);
  $("locus-form").addEventListener("submit", locus);
  $("fit-form").addEventListener("submit", fit);
  $("fit-example").addEventListener("click", fitExample);
  for (const tab of document.querySelectorAll('[role="tab"]')) {
    tab.addEventListener("click", () => selectTab(tab));
    tab.addEventListener("keydown", onTabKey);
  }
  $("download-json").addEventListener("click", () => download("impact.json", "application/json", lastJson));
  $("download-csv").addEventListener("click", async () => {
    const { text } = await post("/impact", lastBody, "text/csv");
    download("impact.csv", "text/csv", text);
  });
  $("status").textContent = "Reading the request fields from /openapi.json…";
  try {
    await loadContract();
  } catch (error) {
    contractMissing(error);
    return;
  }
  $("solve").disabled = false;
  for (const radio of document.querySelectorAll('#model-switch input[type="radio"]')) radio.disabled = false;
  solve();
});
