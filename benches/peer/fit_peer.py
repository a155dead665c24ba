"""The fit's peer: the same fits done the way a researcher would in Python, side by side.

python fit_peer.py [SCENARIOS] [SEED]

Rigid-model pulses (README's whole-impact scenario with e0, e_inf / e0, gamma and tau_eps drawn
at random; 120 samples over 1.2 contact durations), 1 % Gaussian noise of the peak with `sigma`
given, and `e0` and `gamma` fitted from starts off by a factor 2 (gamma by 0.2), two ways:

- head-impact: `head_impact.fit` (in process), its `interval_95` of the parameters it calls
  identifiable;
- the peer: lmfit's `Minimizer` (Levenberg-Marquardt, `leastsq`) on the same residuals of a
  numpy model, the rigid law's transform (docs/model.md) inverted by fixed Talbot
  (Abate-Valko, 64 nodes), then `lmfit.conf_interval` (the F-test profile) at 95 %.

Prints the numpy model's largest deviation from head-impact's pulses (the peer fits the same
law), then for each method: the pairs with an interval, how many cover the truth, how many are
unbounded (an infinite end), the median relative width of the bounded ones and the median wall
time of a fit (interval included), both on one core.
"""

import sys
import time
import warnings

import head_impact
import lmfit
import numpy as np

BASE = {
    "model": "rigid",
    "head": {"mass": 4.5, "velocity": 0.0},
    "impactor": {"mass": 5.0, "velocity": 5.0},
    "contact": {"radius": 0.03, "e0": 4e5, "e_inf": 8e5, "gamma": 0.5, "tau_eps": 1e-3},
}
NODES = 64


def transform(p, e0, e_inf, gamma, tau_eps, m_r, dv):
    """F_bar(p) of the rigid law: E0 (1 + (p tau_sig)^g) dV / (p^2 (1 + (p tau_eps)^g)
    + (1 + (p tau_sig)^g) E0 / m_r), tau_sig = tau_eps (E_inf / E0)^(1/g)."""
    tau_sig = tau_eps * (e_inf / e0) ** (1.0 / gamma)
    retard = 1.0 + np.exp(gamma * np.log(p * tau_sig))
    relax = 1.0 + np.exp(gamma * np.log(p * tau_eps))
    return e0 * retard * dv / (p * p * relax + retard * e0 / m_r)


def force(t, e0, e_inf, gamma, tau_eps, m_r, dv):
    """F(t) for t > 0 by fixed Talbot, zero from the first sample after the peak where it is
    not positive (the contact has ended)."""
    k = np.arange(1, NODES)
    theta = k * np.pi / NODES
    cot = np.cos(theta) / np.sin(theta)
    sigma = theta + (theta * cot - 1.0) * cot
    r = 2.0 * NODES / (5.0 * t)
    s = r[:, None] * (theta * cot + 1j * theta)[None, :]
    args = (e0, e_inf, gamma, tau_eps, m_r, dv)
    terms = np.exp(s * t[:, None]) * transform(s, *args) * (1.0 + 1j * sigma)[None, :]
    first = 0.5 * (transform(r.astype(complex), *args) * np.exp(r * t)).real
    f = r / NODES * (first + terms.real.sum(axis=1))
    # The bodies separate where the force first returns to zero: no force after it.
    after = np.nonzero((f <= 0.0) & (np.arange(len(f)) > np.argmax(f)))[0]
    if len(after):
        f[after[0]:] = 0.0
    return f


def scenario(rng):
    request = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    c = request["contact"]
    c["e0"] = float(4e5 * np.exp(rng.uniform(-1.0, 1.0)))
    c["e_inf"] = float(c["e0"] * rng.uniform(1.5, 4.0))
    c["gamma"] = float(rng.uniform(0.3, 0.9))
    c["tau_eps"] = float(1e-3 * np.exp(rng.uniform(-1.0, 1.0)))
    return request


def pulse(request):
    end = head_impact.impact(dict(request, history=False))["contact_duration"]
    times = [1.2 * end * k / 120 for k in range(1, 121)]
    answer = head_impact.impact(dict(request, output={"times": times}))
    return np.asarray(times), answer["history"]["force"], answer["peak_force"]


def ours(request, t, y, sigma):
    c = request["contact"]
    fit = dict(request, fit=["e0", "gamma"])
    fit["contact"] = dict(c, e0=c["e0"] / 2.0, gamma=c["gamma"] + (0.2 if c["gamma"] < 0.7 else -0.2))
    fit["measured"] = {"time": t.tolist(), "force": y.tolist(), "sigma": sigma}
    start = time.perf_counter()
    answer = head_impact.fit(fit)
    elapsed = time.perf_counter() - start
    out = {}
    for p in answer["parameters"]:
        if p["identifiable"] and p["interval_95"] is not None:
            out[p["name"]] = tuple(p["interval_95"])
    return out, elapsed


def peer(request, t, y, sigma):
    c = request["contact"]
    m_r = 4.5 * 5.0 / (4.5 + 5.0)
    dv = 5.0
    params = lmfit.Parameters()
    params.add("e0", value=c["e0"] / 2.0, min=1.0, max=c["e_inf"])
    params.add("gamma", value=c["gamma"] + (0.2 if c["gamma"] < 0.7 else -0.2), min=1e-3, max=1.0)

    def residual(p):
        f = force(t, p["e0"].value, c["e_inf"], p["gamma"].value, c["tau_eps"], m_r, dv)
        return (f - y) / sigma

    start = time.perf_counter()
    minimizer = lmfit.Minimizer(residual, params)
    result = minimizer.minimize(method="leastsq")
    out = {}
    try:
        with warnings.catch_warnings():
            # lmfit warns where its profile search stalls; the interval it returns is kept.
            warnings.simplefilter("ignore")
            ci = lmfit.conf_interval(minimizer, result, sigmas=[0.95])
        for name in ("e0", "gamma"):
            bounds = [v for level, v in ci[name] if level > 0.0]
            out[name] = (min(bounds), max(bounds))
    except Exception:  # lmfit raises where the covariance or the profile fails
        pass
    elapsed = time.perf_counter() - start
    return out, elapsed


def main():
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 20261224
    rng = np.random.default_rng(seed)
    tallies = {"head-impact": [0, 0, [], []], "lmfit": [0, 0, [], []]}
    done = 0
    deviation = 0.0
    while done < count:
        request = scenario(rng)
        t, y, peak = pulse(request)
        c = request["contact"]
        model = force(t, c["e0"], c["e_inf"], c["gamma"], c["tau_eps"], 4.5 * 5.0 / 9.5, 5.0)
        deviation = max(deviation, float(np.max(np.abs(model - np.asarray(y)))) / peak)
        sigma = 0.01 * peak
        noisy = np.asarray(y) + sigma * rng.standard_normal(len(y))
        done += 1
        for name, method in (("head-impact", ours), ("lmfit", peer)):
            intervals, elapsed = method(request, t, noisy, sigma)
            tally = tallies[name]
            tally[3].append(elapsed)
            for field, (low, high) in intervals.items():
                truth = request["contact"][field]
                tally[0] += 1
                tally[1] += int(low <= truth <= high)
                tally[2].append((high - low) / truth)
    print(f"{count} rigid pulses, 1 % noise with sigma, e0 and gamma fitted, seed {seed}")
    print(f"the numpy model's largest deviation from head-impact's pulses: {deviation:.1e} of the peak")
    print("| method | pairs with an interval | covering the truth | unbounded | median relative width (bounded) | median time per fit |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, (pairs, covered, widths, times) in tallies.items():
        share = covered / pairs if pairs else float("nan")
        bounded = [w for w in widths if np.isfinite(w)]
        print(
            f"| {name} | {pairs} | {covered} ({100 * share:.1f} %) | {len(widths) - len(bounded)} |"
            f" {np.median(bounded):.4f} | {1e3 * np.median(times):.2f} ms |"
        )
    ratio = np.median(tallies["lmfit"][3]) / np.median(tallies["head-impact"][3])
    print(f"time, lmfit / head-impact: {ratio:.0f}x")


if __name__ == "__main__":
    main()
