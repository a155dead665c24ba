#!/usr/bin/env python3
"""Reference answers of the rigid-body model by a method that shares no code with the solver.

    python3 scripts/rigid-reference.py [COUNT] > tests/data/rigid_cases.json   (COUNT default 100)

The rigid-body law of MODEL.md ("The whole impact"), with m_r = M1 M2 / (M1 + M2) and
dV = V02 - V01,

    F_bar(p) = E0 (1 + (p tau_sig)^g) dV / (p^2 (1 + (p tau_eps)^g) + (1 + (p tau_sig)^g) E0 / m_r)

is inverted numerically with mpmath at 30 digits: F(t) = L^-1[F_bar], F'(t) = L^-1[p F_bar]
(F(0) = 0) and the running impulse L^-1[F_bar / p], each by the fixed Talbot contour and checked
against de Hoog's method (the two must agree to 1e-20 of the peak, or the script stops). The
contact duration is the first zero of F after t = 0 (bracketed on a grid, then refined by
bisection-secant), the time of peak the zero of F' before it. Scenarios are drawn with a fixed
seed: masses 0.1 to 20 kg, e_inf 1e4 to 1e10 N/m, e0 / e_inf 0.03 to 1, gamma 0.05 to 1 (a
fifth exactly 1), tau_eps over six decades around 1 / sqrt(e_inf / m_r). Needs mpmath only.
"""

import json
import math
import random
import sys

import mpmath as mp

mp.mp.dps = 30


def log_uniform(rng, lo, hi):
    return 10 ** rng.uniform(math.log10(lo), math.log10(hi))


def draw(rng):
    m1 = log_uniform(rng, 0.1, 20.0)
    m2 = log_uniform(rng, 0.1, 20.0)
    e_inf = log_uniform(rng, 1e4, 1e10)
    e0 = e_inf * log_uniform(rng, 0.03, 1.0)
    gamma = 1.0 if rng.random() < 0.2 else rng.uniform(0.05, 1.0)
    mr = m1 * m2 / (m1 + m2)
    omega = math.sqrt(e_inf / mr)
    tau_eps = log_uniform(rng, 1e-3, 1e3) / omega
    v1 = rng.uniform(-2.0, 1.0)
    v2 = v1 + rng.uniform(0.5, 15.0)
    return {
        "model": "rigid",
        "head": {"mass": m1, "velocity": v1},
        "impactor": {"mass": m2, "velocity": v2},
        "contact": {"radius": 0.03, "e0": e0, "e_inf": e_inf, "gamma": gamma, "tau_eps": tau_eps},
    }


class Law:
    def __init__(self, request):
        c = request["contact"]
        m1 = mp.mpf(request["head"]["mass"])
        m2 = mp.mpf(request["impactor"]["mass"])
        self.mr = m1 * m2 / (m1 + m2)
        self.e0 = mp.mpf(c["e0"])
        self.e_inf = mp.mpf(c["e_inf"])
        self.g = mp.mpf(c["gamma"])
        self.tau_eps = mp.mpf(c["tau_eps"])
        self.tau_sig = self.tau_eps * (self.e_inf / self.e0) ** (1 / self.g)
        self.dv = mp.mpf(request["impactor"]["velocity"]) - mp.mpf(request["head"]["velocity"])
        self.omega = mp.sqrt(self.e_inf / self.mr)
        self.horizon = 200 / self.omega

    def transform(self, p):
        retard = 1 + (p * self.tau_sig) ** self.g
        relax = 1 + (p * self.tau_eps) ** self.g
        return self.e0 * retard * self.dv / (p * p * relax + retard * self.e0 / self.mr)

    def invert(self, f, t, method="talbot"):
        return mp.invertlaplace(f, t, method=method)

    def force(self, t, method="talbot"):
        return self.invert(self.transform, t, method)

    def rate(self, t):
        return self.invert(lambda p: p * self.transform(p), t)

    def impulse(self, t):
        return self.invert(lambda p: self.transform(p) / p, t)


def refine(f, lo, hi, flo):
    """A zero of f in [lo, hi] where f changes sign, by Illinois regula falsi to 1e-25."""
    fhi = f(hi)
    side = 0
    for _ in range(200):
        x = (lo * fhi - hi * flo) / (fhi - flo)
        fx = f(x)
        if fx == 0 or abs(hi - lo) < mp.mpf(10) ** -25 * abs(x):
            return x
        if (fx > 0) == (fhi > 0):
            hi, fhi = x, fx
            if side == -1:
                flo /= 2
            side = -1
        else:
            lo, flo = x, fx
            if side == 1:
                fhi /= 2
            side = 1
    return (lo + hi) / 2


def answer(request):
    law = Law(request)
    # The contact lasts about pi / sqrt(e0 / m_r) to pi / sqrt(e_inf / m_r): a grid over the
    # horizon fine enough to bracket the first zero.
    step = (mp.pi / mp.sqrt(law.e_inf / law.mr)) / 16
    t, previous = step, law.force(step)
    duration = None
    while t < law.horizon:
        nxt = t + step
        value = law.force(nxt)
        if value <= 0:
            duration = refine(law.force, t, nxt, previous)
            break
        t, previous = nxt, value
        step *= 1.05
    end = duration if duration is not None else law.horizon
    # The peak: the first zero of F' (F rises from 0).
    grid = [end * k / 64 for k in range(1, 65)]
    rates = [law.rate(x) for x in grid]
    time_of_peak = None
    for (a, ra), (b, rb) in zip(zip(grid, rates), zip(grid[1:], rates[1:])):
        if ra > 0 and rb <= 0:
            time_of_peak = refine(law.rate, a, b, ra)
            break
    if time_of_peak is None:
        return None
    peak = law.force(time_of_peak)
    times = [end * k / 8 for k in range(1, 8)]
    forces = [law.force(x) for x in times]
    # The second method, at the peak and one sample.
    for x, value in [(time_of_peak, peak), (times[2], forces[2])]:
        other = law.force(x, "dehoog")
        if abs(other - value) > mp.mpf(10) ** -20 * peak:
            raise SystemExit(f"talbot and de Hoog disagree at t = {x}: {value} against {other}")
    return {
        "request": request,
        "expected": {
            "peak_force": float(peak),
            "time_of_peak": float(time_of_peak),
            "contact_duration": None if duration is None else float(duration),
            "impulse": float(law.impulse(end)),
            "times": [float(x) for x in times],
            "forces": [float(f) for f in forces],
        },
    }


def main():
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    rng = random.Random(31)
    cases = []
    while len(cases) < count:
        case = answer(draw(rng))
        if case is not None:
            cases.append(case)
            print(f"{len(cases)}/{count}", file=sys.stderr)
    json.dump(
        {
            "description": "Rigid-body model: F(t) by Talbot inversion of F_bar at 30 digits "
            "(mpmath), checked against de Hoog; generated by scripts/rigid-reference.py",
            "cases": cases,
        },
        sys.stdout,
        indent=1,
    )
    print()


if __name__ == "__main__":
    main()
