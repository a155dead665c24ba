#!/usr/bin/env python3
"""30-digit references for the near-lip scenarios (tests/data/near_lip_cases.json).

    cargo run --release --example near_lip_cases > /tmp/near-lip-scenarios.json
    python3 scripts/near-lip-reference.py /tmp/near-lip-scenarios.json > tests/data/near_lip_cases.json

Needs mpmath (`pip install mpmath`). Independent of the solver's method: each force is the
fixed-Talbot inversion (Abate and Valko 2004) of eq. (37),

    F_bar(p) = E0 (1 + (p tau_sig)^g) ((p + B1) V02 - (p + B2) V01) / f_hat(p),
    f_hat(p) = p (p + B1)(p + B2)(1 + (p tau_eps)^g) + (1 + (p tau_sig)^g)((p + B1) W2 + (p + B2) W1),

whose contour wraps the cut and never comes near its lip, so a pole beside the lip is just a
pole inside the contour. The oscillating pair of poles (|Im p| > 1e-3 |p|), which a contour at
late times can leave to its right, is polished by Newton at the working precision, its terms
R/(p - p_k) are taken out of the transform and R e^{p_k t} added back. The time of peak solves
F'(t) = 0 (F' inverts p F_bar), the contact duration F(t) = 0 (the solver's figures are only the
starting points), the impulse inverts F_bar / p at the contact's end. Every figure is computed
with 64 and with 96 contour nodes (at 80 and 120 digits); the script stops unless the two agree
to 1e-30 of the peak, and writes the 96-node value.
"""

import json
import sys

import mpmath as mp


def transform(c):
    e0, g = mp.mpf(c["e0"]), mp.mpf(c["gamma"])
    b1, b2, w1, w2 = (mp.mpf(c[k]) for k in ("b1", "b2", "w1", "w2"))
    v1, v2 = mp.mpf(c["v1"]), mp.mpf(c["v2"])
    tau_eps, tau_sig = mp.mpf(c["tau_eps"]), mp.mpf(c["tau_sigma"])

    def parts(p):
        retard = 1 + mp.power(p * tau_sig, g)
        relax = 1 + mp.power(p * tau_eps, g)
        cubic = p * (p + b1) * (p + b2)
        spring = (p + b1) * w2 + (p + b2) * w1
        f_hat = cubic * relax + retard * spring
        numerator = e0 * retard * ((p + b1) * v2 - (p + b2) * v1)
        slope = (
            (3 * p * p + 2 * (b1 + b2) * p + b1 * b2) * relax
            + cubic * g * (relax - 1) / p
            + g * (retard - 1) / p * spring
            + retard * (w1 + w2)
        )
        return numerator, f_hat, slope

    return parts


def talbot(f, t, nodes):
    r = mp.mpf(2 * nodes) / (5 * t)
    total = mp.re(f(r)) * mp.exp(r * t) / 2
    for k in range(1, nodes):
        theta = k * mp.pi / nodes
        cot = mp.cot(theta)
        s = r * theta * (cot + 1j)
        sigma = theta + (theta * cot - 1) * cot
        total += mp.re(mp.exp(t * s) * f(s) * (1 + 1j * sigma))
    return r / nodes * total


def secant(f, x):
    """A zero of f near x, to 1e-40 relative."""
    a, b = x, x * (1 + mp.mpf("1e-6"))
    fa, fb = f(a), f(b)
    for _ in range(100):
        c = b - fb * (b - a) / (fb - fa)
        if abs(c - b) < mp.mpf("1e-40") * abs(c):
            return c
        a, fa, b, fb = b, fb, c, f(c)
    raise RuntimeError(f"secant did not converge near {x}")


def figures(case, nodes):
    parts = transform(case["transform"])

    def f_bar(p):
        numerator, f_hat, _ = parts(p)
        return numerator / f_hat

    def newton(p):
        for _ in range(200):
            _, f_hat, slope = parts(p)
            step = f_hat / slope
            p -= step
            if abs(step) < mp.mpf(10) ** (-mp.mp.dps + 5) * abs(p):
                return p
        raise RuntimeError(f"Newton did not converge at {p}")

    poles = [mp.mpc(re, im) for re, im in case["poles"] if abs(im) > 1e-3 * abs(complex(re, im))]
    poles = [newton(p) for p in poles]
    residues = []
    for p in poles:
        numerator, _, slope = parts(p)
        residues.append(numerator / slope)
    terms = list(zip(poles, residues))

    def force(t):
        rest = talbot(lambda p: f_bar(p) - sum(r / (p - q) for q, r in terms), t, nodes)
        return rest + mp.re(sum(r * mp.exp(q * t) for q, r in terms))

    def rate(t):
        rest = talbot(lambda p: p * f_bar(p) - sum(r * q / (p - q) for q, r in terms), t, nodes)
        return rest + mp.re(sum(r * q * mp.exp(q * t) for q, r in terms))

    def impulse(t):
        def rest_bar(p):
            return (f_bar(p) - sum(r / (p - q) for q, r in terms)) / p

        rest = talbot(rest_bar, t, nodes)
        return rest + mp.re(sum(r * (mp.exp(q * t) - 1) / q for q, r in terms))

    start = case["start"]
    time_of_peak = secant(rate, mp.mpf(start["time_of_peak"]))
    contact_duration = secant(force, mp.mpf(start["contact_duration"]))
    return {
        "peak_force": force(time_of_peak),
        "time_of_peak": time_of_peak,
        "contact_duration": contact_duration,
        "impulse": impulse(contact_duration),
        "force_at": [force(mp.mpf(t)) for t in case["times"]],
    }


def main():
    scenarios = json.load(open(sys.argv[1]))
    out = []
    worst = 0
    for k, case in enumerate(scenarios):
        mp.mp.dps = 80
        coarse = figures(case, 64)
        mp.mp.dps = 120
        fine = figures(case, 96)
        peak = fine["peak_force"]
        scalars = ["peak_force", "time_of_peak", "contact_duration", "impulse"]
        gaps = [abs(fine[key] - coarse[key]) / abs(fine[key]) for key in scalars]
        gaps += [abs(a - b) / peak for a, b in zip(fine["force_at"], coarse["force_at"])]
        gap = max(gaps)
        worst = max(worst, gap)
        if gap > mp.mpf("1e-30"):
            raise SystemExit(f"case {k}: 64 and 96 nodes differ by {mp.nstr(gap, 3)}")
        print(f"case {k}: peak {mp.nstr(peak, 20)}, 64/96-node gap {mp.nstr(gap, 3)}", file=sys.stderr)
        out.append(
            {
                "name": f"near-lip-{k:02}",
                "lip_distance": case["lip_distance"],
                "request": case["request"],
                "expect": {
                    **{key: float(fine[key]) for key in scalars},
                    "force_at": [
                        {"t": t, "force": float(f)} for t, f in zip(case["times"], fine["force_at"])
                    ],
                },
            }
        )
    about = (
        "Unequal pairs at gamma 0.95..0.999 with a pole within 1e-6 rad of the lip, four per "
        "decade of that distance (1e-12..1e-6 rad), from examples/near_lip_cases.rs; references by "
        "scripts/near-lip-reference.py: fixed-Talbot inversion of eq. (37) at 96 nodes and 120 "
        f"digits, agreeing with 64 nodes at 80 digits to {float(worst):.1e} (relative; the forces "
        "relative to the peak)."
    )
    json.dump({"about": about, "cases": out}, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
