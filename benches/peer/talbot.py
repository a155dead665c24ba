"""The numpy peer of the benchmark: fixed-Talbot inversion of F_bar(p), eq. (37), vectorised.

python3 talbot.py CASES_JSON [NODES]

For each scenario of CASES_JSON (written by `examples/peer_cases.rs`) the 255 forces after
t = 0 are computed at once: an array of shape (255, NODES) of contour points
s = r theta (cot theta + i), r = 2 NODES / (5 t) (Abate and Valko 2004), F_bar there, and
the weighted sum. Prints the median over rounds of the time per history (us) and the peer's
largest deviation from the solver's forces, relative to the peak force.
"""

import json
import sys
import time

import numpy as np


def force_transform(c, p):
    g = c["gamma"]
    retard = 1.0 + np.exp(g * np.log(p * c["tau_sigma"]))
    relax = 1.0 + np.exp(g * np.log(p * c["tau_eps"]))
    b1, b2, w1, w2 = c["b1"], c["b2"], c["w1"], c["w2"]
    f_hat = p * (p + b1) * (p + b2) * relax + retard * ((p + b1) * w2 + (p + b2) * w1)
    return c["e0"] * retard * ((p + b1) * c["v2"] - (p + b2) * c["v1"]) / f_hat


def talbot(c, t, nodes):
    k = np.arange(1, nodes)
    theta = k * np.pi / nodes
    cot = np.cos(theta) / np.sin(theta)
    sigma = theta + (theta * cot - 1.0) * cot
    r = 2.0 * nodes / (5.0 * t)  # (T,)
    s = r[:, None] * (theta * cot + 1j * theta)[None, :]  # (T, nodes - 1)
    terms = np.exp(s * t[:, None]) * force_transform(c, s) * (1.0 + 1j * sigma)[None, :]
    first = 0.5 * (force_transform(c, r.astype(complex)) * np.exp(r * t)).real
    return r / nodes * (first + terms.real.sum(axis=1))


def main():
    cases = json.load(open(sys.argv[1]))
    nodes = int(sys.argv[2]) if len(sys.argv) > 2 else 32
    prepared = [(c, np.array(c["time"][1:]), np.array(c["force"][1:])) for c in cases]
    worst = 0.0
    for c, t, f in prepared:
        worst = max(worst, np.max(np.abs(talbot(c, t, nodes) - f)) / np.max(f))
    rounds = []
    for _ in range(5):
        start = time.perf_counter()
        for c, t, _ in prepared:
            talbot(c, t, nodes)
        rounds.append((time.perf_counter() - start) * 1e6 / len(prepared))
    rounds.sort()
    print(f"numpy_us_per_history {rounds[len(rounds) // 2]:.2f}")
    print(f"numpy_worst_deviation_of_peak {worst:.2e}")


if __name__ == "__main__":
    main()
