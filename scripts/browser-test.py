#!/usr/bin/env python3
"""Drives headless Chromium through chromedriver's W3C WebDriver HTTP API (standard library
only) against a running head-impact server, and checks the page at GET /:

1. the form is the served OpenAPI document's: every numeric property of ShellParameters and
   ContactParameters has a labelled input head.<p>, impactor.<p>, contact.<p> showing the unit
   of its description and prefilled with ImpactRequest.example; head_mass and output.samples
   hold their own examples; the rigid bodies' own fields (head.mass, impactor.mass) are hidden;
   every input has a label; the sweep's parameter list is exactly SweepOverRange.parameter's
   enum less output.* and less the rigid bodies' own fields;
2. on load the page computes the example and draws the force plot (one curve, 256 points);
3. every number it shows equals the API's answer for the same request body (the exact value in
   `data-value`, the displayed text to its 5 significant digits); it says the answer is the
   shock stage's, shows the answer's warnings (shock_stage_only) and prints the risks below
   1e-6 as "< 1e-6";
4. the sweep and root-locus tabs draw their plots; the fit tab fits the example's own force
   history (CSV) back to the form's values and draws the fitted curve over the data;
5. switching to the rigid model shows its fields only (mass and velocity of both bodies, no
   shell field, no head_mass), prefills and computes the rigid example (the request is exactly
   that example with the output grid), shows its figures, separation and derived quantities as
   the API answers them (contact in milliseconds, HIC15 437), no antipode arrival, says it is the
   whole impact; its sweep lists head.mass and impactor.mass and no shell field and sweeps
   head.mass, its root locus draws; switching back restores and computes the shells' values;
6. an invalid value (contact.gamma = 1.5, submitted with the Enter key) shows the service's
   message next to that field, marks it invalid and moves the focus to it;
7. on a 400 px wide window nothing overflows sideways;
8. with a document that declares one more field (ShellParameters.wall_damping, and in the sweep
   enum), the page shows it in both bodies and in the sweep list and still computes; with no
   document (GET /openapi.json answering 503) the form's problem box says so and nothing can be
   submitted. Both by rewriting the page's fetch before it loads (chromedriver's CDP command
   Page.addScriptToEvaluateOnNewDocument), the server untouched.

Saves a screenshot of the full-width page (and one of the narrow window, and one without the
document).

    browser-test.py --app URL --driver URL --profile DIR --screenshot FILE.png
"""

import argparse
import base64
import json
import re
import sys
import time
import urllib.request

ELEMENT = "element-6066-11e4-a52e-4f735466cecf"
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
]


class Browser:
    """A WebDriver session."""

    def __init__(self, driver, profile):
        self.driver = driver
        capabilities = {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": "/usr/bin/chromium",
                "args": CHROMIUM_FLAGS + [f"--user-data-dir={profile}", "--window-size=1280,2100"],
            },
        }
        answer = self.call("POST", "/session", {"capabilities": {"alwaysMatch": capabilities}})
        self.session = f"/session/{answer['sessionId']}"

    def call(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(
            self.driver + path, data=data, method=method,
            headers={"Content-Type": "application/json"},
        )
        with urllib.request.urlopen(request, timeout=60) as response:
            return json.load(response)["value"]

    def do(self, method, path, body=None):
        return self.call(method, self.session + path, body)

    def script(self, source, *args):
        return self.do("POST", "/execute/sync", {"script": source, "args": list(args)})

    def element(self, css):
        return self.do("POST", "/element", {"using": "css selector", "value": css})[ELEMENT]

    def wait_for(self, what, source, timeout=30.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.script(source)
            if value:
                return value
            time.sleep(0.1)
        raise AssertionError(f"timed out waiting for {what}")

    def cdp(self, command, params):
        return self.do("POST", "/goog/cdp/execute", {"cmd": command, "params": params})

    def before_each_page(self, source):
        """Runs `source` in every new document before its own scripts; returns the identifier."""
        return self.cdp("Page.addScriptToEvaluateOnNewDocument", {"source": source})["identifier"]

    def screenshot(self, path):
        with open(path, "wb") as file:
            file.write(base64.b64decode(self.do("GET", "/screenshot")))

    def quit(self):
        try:
            self.call("DELETE", self.session)
        except Exception as error:  # the browser may already be gone
            print(f"browser-test: closing the session: {error}", file=sys.stderr)


def api(app, path, body, accept="application/json"):
    request = urllib.request.Request(
        app + path, data=body.encode(), method="POST",
        headers={"Content-Type": "application/json", "Accept": accept},
    )
    with urllib.request.urlopen(request, timeout=60) as response:
        return response.read()


UNITS = {
    "": 1.0, "N": 1.0, "kN": 1e3, "MN": 1e6, "s": 1.0, "ns": 1e-9, "µs": 1e-6, "ms": 1e-3,
    "Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "kg": 1.0, "g": 1.0, "m/s": 1.0, "N s": 1.0, "N/m": 1.0, "rad/s": 1.0,
}


def shown_quantity(text):
    """'10.633 kN' -> 10633.0 (in the base unit)."""
    number, _, unit = text.partition(" ")
    return float(number) * UNITS[unit]


# The figures the page shows: cell id and where the API's answer has it.
FIGURES = [
    ("peak-force", ["peak_force"]),
    ("time-of-peak", ["time_of_peak"]),
    ("contact-duration", ["contact_duration"]),
    ("impulse", ["impulse"]),
    ("head-mass", ["severity", "head_mass"]),
    ("peak-pressure", ["severity", "peak_contact_pressure"]),
    ("peak-acceleration", ["severity", "rigid_head_acceleration", "peak_acceleration", "value"]),
    ("hic15", ["severity", "rigid_head_acceleration", "hic15", "value"]),
    ("hic36", ["severity", "rigid_head_acceleration", "hic36", "value"]),
    ("gsi", ["severity", "rigid_head_acceleration", "gsi"]),
    ("velocity-change", ["severity", "head_velocity_change"]),
]

# The rigid model's own figures.
RIGID_FIGURES = [
    ("clip", ["severity", "rigid_head_acceleration", "clip_3ms", "continuous"]),
    ("restitution", ["separation", "restitution"]),
    ("head-velocity-after", ["separation", "head_velocity"]),
    ("impactor-velocity-after", ["separation", "impactor_velocity"]),
    ("reduced-mass", ["derived", "reduced_mass"]),
    ("relaxed-frequency", ["derived", "relaxed_frequency"]),
    ("unrelaxed-frequency", ["derived", "unrelaxed_frequency"]),
    ("tau-sigma", ["derived", "tau_sigma"]),
]

# The page's example of the rigid model (the README's).
RIGID_EXAMPLE = {
    "head": {"mass": 4.5, "velocity": 0.0},
    "impactor": {"mass": 5.0, "velocity": 5.0},
    "contact": {"radius": 0.03, "e0": 400000.0, "e_inf": 800000.0, "gamma": 0.5, "tau_eps": 0.001},
}

CURVES = "return document.querySelectorAll('#{} svg polyline[stroke-width=\"5\"]').length"


def get_json(app, path):
    with urllib.request.urlopen(app + path, timeout=60) as response:
        return json.load(response)


def expected_unit(description):
    """The unit the page should show: the first parenthesis of the description, up to ; or ,."""
    match = re.search(r"\(([^)]*)\)", description)
    unit = re.split(r"[;,]", match.group(1))[0].strip() if match else ""
    return re.sub(r"\^(-?\d+)", lambda m: m.group(1).translate(str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")), unit)


def numeric(schema):
    kinds = schema.get("type", [])
    kinds = kinds if isinstance(kinds, list) else [kinds]
    return "number" in kinds or "integer" in kinds


FIELD = """
    const input = document.querySelector(`#scenario input[name="${CSS.escape(arguments[0])}"]`);
    if (!input) return null;
    const label = document.querySelector(`label[for="${CSS.escape(input.id)}"]`);
    return {id: input.id, value: input.value, label: label && label.textContent,
            unit: label && label.querySelector('.unit') && label.querySelector('.unit').textContent,
            fieldset: input.closest('fieldset').dataset.fields, hidden: input.closest('.field').hidden};
"""

STATE = "const s = document.body.dataset.state; return s === 'done' || s === 'problem' ? s : null"

SWEEP_OPTIONS = "return [...document.getElementById('sweep-parameter').options].map((o) => o.value)"


def own_fields(schemas):
    """The body fields of the shells alone and of the rigid bodies alone."""
    shell = set(schemas["ShellParameters"]["properties"])
    rigid = set(schemas["RigidBodyParameters"]["properties"])
    return ({f"{b}.{p}" for b in ["head", "impactor"] for p in shell - rigid},
            {f"{b}.{p}" for b in ["head", "impactor"] for p in rigid - shell})


def sweep_list(schemas, excluded):
    enum = schemas["SweepOverRange"]["properties"]["parameter"]["enum"]
    return [p for p in enum if not p.startswith("output.") and p not in excluded]


def value_at(answer, path):
    for key in path:
        answer = answer[key]
    return answer


def check_figures(browser, answer, figures):
    """Every cell of `figures` shows the API's number: exactly in data-value, to 5 digits as text."""
    for cell, path in figures:
        expected = value_at(answer, path)
        text, exact = browser.script(
            "const c = document.getElementById(arguments[0]); return [c.textContent, c.dataset.value]",
            cell)
        assert float(exact) == expected, f"{cell}: data-value {exact}, the API says {expected}"
        shown = shown_quantity(text)
        assert abs(shown - expected) <= 5e-5 * abs(expected), f"{cell}: shows {text!r}, the API says {expected}"


NOTES = """
    const box = document.getElementById('warnings-box');
    const rows = [...document.getElementById('risk').tBodies[0].rows];
    return {scope: document.getElementById('model-scope').textContent,
            warnings: box.hidden ? [] : [...box.querySelectorAll('li')].map((li) => [li.dataset.code, li.textContent]),
            risk: rows.map((r) => [r.cells[2].textContent, r.cells[2].dataset.value]),
            antipode: !document.getElementById('antipode').closest('tr').hidden,
            rigid: [!document.getElementById('separation').hidden, !document.getElementById('derived-rigid').hidden]};
"""


def check_notes(browser, answer, scope):
    """The words on what the model answers, the answer's warnings, the risks (< 1e-6 below 1e-6)
    and which model's rows are shown. Returns the shown risks and warnings."""
    notes = browser.script(NOTES)
    assert notes["scope"].startswith(scope), f"the page says {notes['scope']!r}"
    expected = [[w["code"], w["message"]] for w in answer["warnings"]]
    assert notes["warnings"] == expected, f"the page warns {notes['warnings']}, the API {expected}"
    probabilities = [p["probability"] for curve in answer["severity"]["rigid_head_acceleration"]["risk"]
                     for p in curve["probabilities"]]
    assert len(notes["risk"]) == len(probabilities), notes["risk"]
    for (text, exact), p in zip(notes["risk"], probabilities):
        assert float(exact) == p, f"risk data-value {exact}, the API says {p}"
        if p < 1e-6:
            assert text == "< 1e-6", f"the risk {p} shows as {text!r}"
        else:
            assert abs(float(text) - p) <= 5e-3 * p, f"the risk {p} shows as {text!r}"
    rigid = "reduced_mass" in answer["derived"]
    assert notes["antipode"] == (answer["severity"].get("antipode_arrival") is not None), notes
    assert notes["rigid"] == [rigid, rigid], notes
    return [text for text, _ in notes["risk"]], notes["warnings"]


def check_form(browser, doc):
    """The form and the sweep list are those of the served document."""
    schemas = doc["components"]["schemas"]
    example = schemas["ImpactRequest"]["example"]
    checked = 0
    for schema, bodies in [("ShellParameters", ["head", "impactor"]), ("ContactParameters", ["contact"])]:
        for name, prop in schemas[schema]["properties"].items():
            if not numeric(prop):
                continue
            for body in bodies:
                path = f"{body}.{name}"
                field = browser.script(FIELD, path)
                assert field, f"no input named {path}"
                assert field["id"] == path, f"{path}: id {field['id']}"
                assert field["label"], f"{path}: no label"
                unit = expected_unit(prop["description"])
                assert unit and field["unit"] == unit, f"{path}: unit {field['unit']!r}, the document says {unit!r}"
                assert float(field["value"]) == example[body][name], f"{path}: {field['value']} vs {example[body][name]}"
                assert field["fieldset"] == (body if body != "contact" else "*"), f"{path} in {field['fieldset']}"
                assert not field["hidden"], f"{path} is hidden"
                checked += 1
    shell_only, rigid_only = own_fields(schemas)
    for path in rigid_only:
        field = browser.script(FIELD, path)
        assert field and field["hidden"], f"{path} is shown for the shells: {field}"
    own = [("head_mass", schemas["ImpactRequest"]["properties"]["head_mass"]),
           ("output.samples", schemas["OutputGrid"]["properties"]["samples"])]
    for path, prop in own:
        field = browser.script(FIELD, path)
        assert field and float(field["value"]) == prop["example"] and not field["hidden"], f"{path}: {field}"
        assert field["unit"] == expected_unit(prop["description"]), f"{path}: unit {field['unit']!r}"
    unlabelled = browser.script("""
        return [...document.querySelectorAll('input, select')].filter((e) =>
          !document.querySelector(`label[for="${CSS.escape(e.id)}"]`)).map((e) => e.name || e.id)""")
    assert not unlabelled, f"inputs without a label: {unlabelled}"
    options = browser.script(SWEEP_OPTIONS)
    enum = sweep_list(schemas, rigid_only)
    assert options == enum, f"the sweep lists {options}, the document's enum less the rigid fields is {enum}"
    print(f"browser-test: the form has the document's {checked} body and contact fields (units, example values),"
          f" head_mass and output.samples, {' '.join(sorted(rigid_only))} hidden;"
          f" the sweep lists its {len(enum)} shells parameters")


CHOOSE = """
    const select = document.getElementById('sweep-parameter');
    select.value = arguments[0];
    select.dispatchEvent(new Event('change'));
    return [document.getElementById('range.min').value, document.getElementById('range.max').value,
            document.getElementById('sweep-unit-min').textContent];
"""


def check_sweep_ranges(browser):
    """Default ranges: 0.5x to 1.5x the form's value with its unit, or the page's own choice."""
    chosen = browser.script("return document.getElementById('sweep-parameter').value")
    e0 = float(browser.script("return document.querySelector('[name=\"contact.e0\"]').value"))
    low, high, unit = browser.script(CHOOSE, "contact.e0")
    # Shown to 4 significant digits.
    close = abs(float(low) - 0.5 * e0) <= 5e-4 * e0 and abs(float(high) - 1.5 * e0) <= 5e-4 * e0
    assert close and unit == "N/m", (low, high, unit)
    assert browser.script(CHOOSE, "head.velocity") == ["0", "2", "m/s"]
    assert browser.script(CHOOSE, "contact.gamma") == ["0.2", "1", "1"]
    browser.script(CHOOSE, chosen)
    print(f"browser-test: the sweep starts on {chosen}; contact.e0 defaults to {low}..{high} {unit}")


# A document with one more field, as if the contract had declared it.
EXTRA_FIELD = """
const fetchFromPage = window.fetch;
window.fetch = async (url, init) => {
  const response = await fetchFromPage(url, init);
  if (String(url) !== "/openapi.json") return response;
  const doc = await response.json();
  doc.components.schemas.ShellParameters.properties.wall_damping = {
    type: "number", format: "double", minimum: 0,
    description: "Wall damping c, in newton seconds per metre (N s/m). Range: c >= 0.",
  };
  doc.components.schemas.SweepOverRange.properties.parameter.enum.push("head.wall_damping");
  return new Response(JSON.stringify(doc), {headers: {"content-type": "application/json"}});
};
"""

NO_DOCUMENT = """
const fetchFromPage = window.fetch;
window.fetch = (url, init) => String(url) === "/openapi.json"
  ? Promise.resolve(new Response("", {status: 503})) : fetchFromPage(url, init);
"""


def check_other_documents(browser, app, screenshot):
    script = browser.before_each_page(EXTRA_FIELD)
    browser.do("POST", "/url", {"url": app + "/"})
    state = browser.wait_for("the answer with an extra field", STATE)
    assert state == "done", f"with an extra (empty) field the example did not compute: {state}"
    for body in ["head", "impactor"]:
        field = browser.script(FIELD, f"{body}.wall_damping")
        assert field and field["unit"] == "N s/m" and field["value"] == "" and field["fieldset"] == body, field
        assert field["label"].startswith("Wall damping c"), field
    options = browser.script("return [...document.getElementById('sweep-parameter').options].map((o) => o.value)")
    assert options[-1] == "head.wall_damping", options
    browser.cdp("Page.removeScriptToEvaluateOnNewDocument", {"identifier": script})
    print("browser-test: a field added to the document appears in both bodies and the sweep list")

    script = browser.before_each_page(NO_DOCUMENT)
    browser.do("POST", "/url", {"url": app + "/"})
    browser.wait_for("the missing document", "return document.body.dataset.state === 'problem'")
    box, disabled = browser.script("""
        const box = document.getElementById('form-problem');
        return [box.hidden ? null : box.textContent, document.getElementById('solve').disabled]""")
    assert box and "/openapi.json" in box and "503" in box, f"the problem box says {box!r}"
    assert disabled, "the solve button is enabled without a form"
    browser.screenshot(screenshot.replace(".png", "-no-document.png"))
    browser.cdp("Page.removeScriptToEvaluateOnNewDocument", {"identifier": script})
    print(f"browser-test: without the document the form says {box!r}")


def check_fit(browser):
    """The fit tab fits the example's own force history (as CSV) and shows the estimates, which
    are the form's values, and draws the fitted curve over the data."""
    browser.do("POST", f"/element/{browser.element('#tab-fit')}/click", {})
    browser.do("POST", f"/element/{browser.element('#fit-example')}/click", {})
    browser.do("POST", f"/element/{browser.element('#fit-form button[type=submit]')}/click", {})
    rows = browser.wait_for("the fit's estimates", """
        const table = document.getElementById('fit-table');
        return !table.hidden && document.getElementById('fit-status').textContent === 'Done.'
          ? table.tBodies[0].rows.length : 0""")
    assert rows == 4, f"the fit table has {rows} rows"
    dots, points = browser.script("""
        return [document.querySelectorAll('#fit-plot svg circle.measured').length,
                document.querySelector('#fit-plot svg polyline.fitted').getAttribute('points').trim().split(/\\s+/).length]""")
    assert dots == 256 and points == 256, f"the fit plot has {dots} data points and a curve of {points}"
    shown, given = browser.script("""
        return [document.getElementById('fit-table').tBodies[0].rows[0].cells[1].textContent,
                document.querySelector('[name="contact.e0"]').value]""")
    assert abs(shown_quantity(shown) / float(given) - 1) <= 5e-5, f"fitted e0 {shown!r}, the data's {given}"
    print(f"browser-test: the fit tab fits the example's pulse ({rows} estimates, e0 {shown}) and draws it")


SWITCHED = """
    return document.body.dataset.model === arguments[0] && document.body.dataset.state === 'done'
      && JSON.parse(document.getElementById('request-body').textContent).model === arguments[0]"""

REQUEST = "return JSON.parse(document.getElementById('request-body').textContent)"


def switch_model(browser, name):
    browser.do("POST", f"/element/{browser.element(f'input[name=model][value={name}]')}/click", {})
    browser.wait_for(f"the {name} answer", SWITCHED.replace("arguments[0]", json.dumps(name)))
    return browser.script(REQUEST)


def check_rigid(browser, app, doc, shells_body):
    """The rigid model: its fields, its example computed and shown, its sweep and locus; then
    the shells again."""
    schemas = doc["components"]["schemas"]
    shell_only, rigid_only = own_fields(schemas)
    browser.do("POST", f"/element/{browser.element('#tab-history')}/click", {})
    body = switch_model(browser, "rigid")
    samples = schemas["OutputGrid"]["properties"]["samples"]["example"]
    expected_body = {"model": "rigid", **RIGID_EXAMPLE, "output": {"samples": samples}}
    assert body == expected_body, f"the rigid request is {body}"
    for path in sorted(shell_only | {"head_mass"}):
        field = browser.script(FIELD, path)
        assert field and field["hidden"], f"{path} is shown for the rigid bodies: {field}"
    for path in sorted(rigid_only | {"head.velocity", "impactor.velocity"}):
        field = browser.script(FIELD, path)
        assert field and not field["hidden"] and field["unit"] in ("kg", "m/s"), f"{path}: {field}"

    answer = json.loads(api(app, "/impact", json.dumps(body)))
    check_figures(browser, answer, FIGURES + RIGID_FIGURES)
    risks, warnings = check_notes(browser, answer, "Whole impact")
    duration, hic = browser.script("""
        return [document.getElementById('contact-duration').textContent, document.getElementById('hic15').textContent]""")
    assert duration.endswith(" ms") and abs(shown_quantity(duration) - 6.29e-3) < 5e-5, duration
    assert round(float(hic)) == 437, hic
    print(f"browser-test: the rigid example computes (contact {duration}, HIC15 {hic},"
          f" {len(FIGURES) + len(RIGID_FIGURES)} figures as the API's, risks {risks[0]}..{risks[-1]},"
          f" {len(warnings)} warnings, no antipode arrival)")

    browser.do("POST", f"/element/{browser.element('#tab-sweep')}/click", {})
    options = browser.script(SWEEP_OPTIONS)
    enum = sweep_list(schemas, shell_only | {"head_mass"})
    assert options == enum and "head.mass" in options, f"the rigid sweep lists {options}, not {enum}"
    low, high, unit = browser.script(CHOOSE, "head.mass")
    assert (low, high, unit) == ("2.25", "6.75", "kg"), (low, high, unit)
    browser.script("document.getElementById('sweep-plot').replaceChildren()")
    browser.do("POST", f"/element/{browser.element('#sweep-form button[type=submit]')}/click", {})
    curves = browser.wait_for("the rigid sweep plot", CURVES.format("sweep-plot"))
    first = browser.script("return document.getElementById('sweep-table').tBodies[0].rows[0].cells[0].textContent")
    assert curves == 5 and first == "2.25 kg", f"the rigid sweep has {curves} curves, its first value {first!r}"
    browser.do("POST", f"/element/{browser.element('#tab-locus')}/click", {})
    browser.script("document.getElementById('locus-plot').replaceChildren()")
    browser.do("POST", f"/element/{browser.element('#locus-form button[type=submit]')}/click", {})
    branches = browser.wait_for("the rigid root-locus plot", CURVES.format("locus-plot"))
    print(f"browser-test: the rigid sweep lists {len(options)} parameters and sweeps head.mass"
          f" ({curves} curves), the rigid locus draws {branches} branches")

    browser.do("POST", f"/element/{browser.element('#tab-history')}/click", {})
    body = switch_model(browser, "shells")
    assert body == shells_body, f"back to the shells the request is {body}, it was {shells_body}"
    answer = json.loads(api(app, "/impact", json.dumps(body)))
    check_figures(browser, answer, FIGURES)
    check_notes(browser, answer, "Shock stage")
    print("browser-test: switching back to the shells restores and computes their values")


def check(browser, app, screenshot):
    browser.do("POST", "/url", {"url": app + "/"})
    state = browser.wait_for("the example's answer", STATE)
    assert state == "done", f"the example did not compute: {state}"
    doc = get_json(app, "/openapi.json")
    check_form(browser, doc)
    points = browser.wait_for("the force plot", """
        const curve = document.querySelectorAll('#force-plot svg polyline[stroke-width="5"]');
        return curve.length === 1 ? curve[0].getAttribute('points').trim().split(/\\s+/).length : 0""")
    assert points == 256, f"the plotted curve has {points} points"
    print(f"browser-test: the example is plotted, one curve of {points} points")

    body = browser.script("return document.getElementById('request-body').textContent")
    answer = json.loads(api(app, "/impact", body))
    check_figures(browser, answer, FIGURES)
    peak = browser.script("return document.getElementById('peak-force').textContent")
    risks, warnings = check_notes(browser, answer, "Shock stage")
    assert "< 1e-6" in risks and [code for code, _ in warnings] == ["shock_stage_only"], (risks, warnings)
    print(f"browser-test: the {len(FIGURES)} figures shown equal the API's answer (peak {peak});"
          f" {risks.count('< 1e-6')} of {len(risks)} risks show as '< 1e-6'; the warning {warnings[0][0]} is shown")

    browser.do("POST", f"/element/{browser.element('#tab-sweep')}/click", {})
    check_sweep_ranges(browser)
    browser.do("POST", f"/element/{browser.element('#sweep-form button[type=submit]')}/click", {})
    curves = browser.wait_for("the sweep plot", CURVES.format("sweep-plot"))
    assert curves == 5, f"the sweep plot has {curves} curves"
    browser.do("POST", f"/element/{browser.element('#tab-locus')}/click", {})
    browser.do("POST", f"/element/{browser.element('#locus-form button[type=submit]')}/click", {})
    branches = browser.wait_for("the root-locus plot", CURVES.format("locus-plot"))
    print(f"browser-test: the sweep tab draws {curves} curves, the locus tab {branches} branches")
    check_fit(browser)
    check_rigid(browser, app, doc, json.loads(body))

    gamma = browser.element('[name="contact.gamma"]')
    browser.do("POST", f"/element/{gamma}/clear", {})
    # Typed and submitted from the keyboard (Enter).
    browser.do("POST", f"/element/{gamma}/value", {"text": "1.5\ue007"})
    browser.wait_for("the problem", "return document.body.dataset.state === 'problem'")
    message = browser.wait_for("the field error", """
        const e = document.getElementById('error-contact.gamma'); return e && e.textContent""")
    expected = json.loads(api_problem(app, body.replace('"gamma":0.6', '"gamma":1.5')))
    assert message == expected["errors"][0]["message"], f"{message!r} vs {expected}"
    invalid, focused = browser.script("""
        const input = document.querySelector('[name="contact.gamma"]');
        return [input.getAttribute('aria-invalid'), document.activeElement === input]""")
    assert invalid == "true" and focused, f"aria-invalid {invalid}, focused {focused}"
    print(f"browser-test: contact.gamma = 1.5 shows {message!r} next to the field")
    browser.screenshot(screenshot)

    browser.do("POST", "/window/rect", {"width": 400, "height": 900})
    overflow = browser.script("return document.documentElement.scrollWidth - window.innerWidth")
    assert overflow <= 0, f"the page is {overflow} px wider than a 400 px window"
    browser.screenshot(screenshot.replace(".png", "-narrow.png"))
    print(f"browser-test: no sideways overflow at 400 px; screenshot {screenshot}")
    browser.do("POST", "/window/rect", {"width": 1280, "height": 2100})
    check_other_documents(browser, app, screenshot)


def api_problem(app, body):
    try:
        api(app, "/impact", body)
    except urllib.error.HTTPError as error:
        return error.read()
    raise AssertionError("the invalid request was accepted")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--app", required=True)
    parser.add_argument("--driver", required=True)
    parser.add_argument("--profile", required=True)
    parser.add_argument("--screenshot", required=True)
    args = parser.parse_args()
    browser = Browser(args.driver, args.profile)
    try:
        check(browser, args.app, args.screenshot)
    finally:
        browser.quit()
    print("browser-test: passed")


if __name__ == "__main__":
    main()
