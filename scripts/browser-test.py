#!/usr/bin/env python3
"""Drives headless Chromium through chromedriver's W3C WebDriver HTTP API (standard library
only) against a running head-impact server, and checks the page at GET /:

1. on load the page computes the example and draws the force plot (one curve, 256 points);
2. every number it shows equals the API's answer for the same request body (the exact value in
   `data-value`, the displayed text to its 5 significant digits);
3. the sweep and root-locus tabs draw their plots;
4. an invalid value (contact.gamma = 1.5, submitted with the Enter key) shows the service's
   message next to that field, marks it invalid and moves the focus to it;
5. on a 400 px wide window nothing overflows sideways.

Saves a screenshot of the full-width page (and one of the narrow window).

    browser-test.py --app URL --driver URL --profile DIR --screenshot FILE.png
"""

import argparse
import base64
import json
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
    "Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "kg": 1.0, "g": 1.0, "m/s": 1.0, "N s": 1.0,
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

CURVES = "return document.querySelectorAll('#{} svg polyline[stroke-width=\"5\"]').length"


def check(browser, app, screenshot):
    browser.do("POST", "/url", {"url": app + "/"})
    state = browser.wait_for("the example's answer", "const s = document.body.dataset.state;"
                             " return s === 'done' || s === 'problem' ? s : null")
    assert state == "done", f"the example did not compute: {state}"
    points = browser.wait_for("the force plot", """
        const curve = document.querySelectorAll('#force-plot svg polyline[stroke-width="5"]');
        return curve.length === 1 ? curve[0].getAttribute('points').trim().split(/\\s+/).length : 0""")
    assert points == 256, f"the plotted curve has {points} points"
    print(f"browser-test: the example is plotted, one curve of {points} points")

    body = browser.script("return document.getElementById('request-body').textContent")
    answer = json.loads(api(app, "/impact", body))
    for cell, path in FIGURES:
        expected = answer
        for key in path:
            expected = expected[key]
        text, exact = browser.script(
            "const c = document.getElementById(arguments[0]); return [c.textContent, c.dataset.value]",
            cell)
        assert float(exact) == expected, f"{cell}: data-value {exact}, the API says {expected}"
        shown = shown_quantity(text)
        assert abs(shown - expected) <= 5e-5 * abs(expected), f"{cell}: shows {text!r}, the API says {expected}"
    peak = browser.script("return document.getElementById('peak-force').textContent")
    print(f"browser-test: the {len(FIGURES)} figures shown equal the API's answer (peak {peak})")

    browser.do("POST", f"/element/{browser.element('#tab-sweep')}/click", {})
    browser.do("POST", f"/element/{browser.element('#sweep-form button[type=submit]')}/click", {})
    curves = browser.wait_for("the sweep plot", CURVES.format("sweep-plot"))
    assert curves == 5, f"the sweep plot has {curves} curves"
    browser.do("POST", f"/element/{browser.element('#tab-locus')}/click", {})
    browser.do("POST", f"/element/{browser.element('#locus-form button[type=submit]')}/click", {})
    branches = browser.wait_for("the root-locus plot", CURVES.format("locus-plot"))
    print(f"browser-test: the sweep tab draws {curves} curves, the locus tab {branches} branches")
    browser.do("POST", f"/element/{browser.element('#tab-history')}/click", {})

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
