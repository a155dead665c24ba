#!/usr/bin/env python3
"""How far two builds' answers are apart, over the same scenarios.

    python3 scripts/compare-answers.py OLD_BINARY NEW_BINARY [COUNT]     (COUNT default 3000)

Writes one ndjson batch: the three reference cases (tests/data/impact_cases.json), the 24
near-lip cases (tests/data/near_lip_cases.json) and COUNT random scenarios drawn with a fixed
seed (shells 2..15 cm, 1..12 mm thick, 800..8000 kg/m^3, E 0.1..250 GPa; a fifth of the pairs
equal; contact radius 2..30 % of the smaller shell, E0/E_inf 0.02..1, gamma mostly 0.1..0.95
with some near 1 and some equal to 1, tau_eps 1e-9..1e-3 s; 64 samples each). Runs
`BINARY batch` of each build on it and prints the members that only the new answers have
(compared without them), how many answers are otherwise the same (as JSON: every number's
shortest round-trip text), which scenarios changed status (answered against refused), and the
largest change of each
figure: relative for the peak, its time, the duration and the impulse, relative to the peak for
the forces. Only the standard library; a pure function of the two binaries.
"""

import json
import math
import random
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def log_uniform(rng, lo, hi):
    return 10 ** rng.uniform(math.log10(lo), math.log10(hi))


def shell(rng, velocity):
    return {
        "radius": log_uniform(rng, 0.02, 0.15),
        "thickness": log_uniform(rng, 0.001, 0.012),
        "density": log_uniform(rng, 800, 8000),
        "youngs_modulus": log_uniform(rng, 1e8, 2.5e11),
        "poisson_ratio": rng.uniform(0.05, 0.45),
        "velocity": velocity,
    }


def scenarios(count):
    for name in ("impact_cases.json", "near_lip_cases.json"):
        for case in json.loads((ROOT / "tests" / "data" / name).read_text())["cases"]:
            yield case["request"]
    rng = random.Random(7)
    for _ in range(count):
        head = shell(rng, rng.uniform(-2, 1))
        impactor = shell(rng, head["velocity"] + rng.uniform(0.3, 10))
        if rng.random() < 0.2:
            impactor = dict(head, velocity=head["velocity"] + rng.uniform(0.3, 10))
        e_inf = log_uniform(rng, 1e8, 5e10)
        if rng.random() < 0.3:
            gamma = rng.choice([rng.uniform(0.05, 0.99), rng.uniform(0.9, 0.999), 1.0])
        else:
            gamma = rng.uniform(0.1, 0.95)
        yield {
            "head": head,
            "impactor": impactor,
            "contact": {
                "radius": min(head["radius"], impactor["radius"]) * rng.uniform(0.02, 0.3),
                "e0": e_inf * rng.uniform(0.02, 1.0),
                "e_inf": e_inf,
                "gamma": gamma,
                "tau_eps": log_uniform(rng, 1e-9, 1e-3),
            },
            "output": {"samples": 64},
        }


def answers(binary, batch):
    run = subprocess.run([binary, "batch", batch], capture_output=True, check=True, text=True)
    return {line["index"]: line for line in map(json.loads, run.stdout.splitlines())}


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    count = int(sys.argv[3]) if len(sys.argv) == 4 else 3000
    with tempfile.TemporaryDirectory() as work:
        batch = str(Path(work) / "scenarios.ndjson")
        with open(batch, "w") as out:
            for request in scenarios(count):
                out.write(json.dumps(request) + "\n")
        old, new = answers(sys.argv[1], batch), answers(sys.argv[2], batch)
    same, status, worst, added = 0, [], {}, {}

    def note(figure, change, index):
        if change > worst.get(figure, (0.0, None))[0]:
            worst[figure] = (change, index)

    for index, before in old.items():
        after = new[index]
        if before.get("result") is not None and after.get("result") is not None:
            extra = set(after["result"]) - set(before["result"])
            for key in extra:
                added[key] = added.get(key, 0) + 1
            result = {k: v for k, v in after["result"].items() if k not in extra}
            after = dict(after, result=result)
        if json.dumps(before, sort_keys=True) == json.dumps(after, sort_keys=True):
            same += 1
            continue
        a, b = before.get("result"), after.get("result")
        if (a is None) != (b is None):
            status.append(index)
            continue
        if a is None:
            continue
        for figure in ("peak_force", "time_of_peak", "contact_duration", "impulse"):
            if a.get(figure) and b.get(figure) is not None:
                note(figure, abs(a[figure] - b[figure]) / abs(a[figure]), index)
        forces = zip(a["history"]["force"], b["history"]["force"])
        note("force / peak", max(abs(x - y) for x, y in forces) / a["peak_force"], index)
    for key, n in sorted(added.items()):
        print(f"member only in the new answers: {key} ({n} answers)")
    print(f"{same} of {len(old)} answers otherwise the same")
    print(f"status changed (answered against refused): {status or 'none'}")
    for figure, (change, index) in worst.items():
        print(f"largest change of {figure}: {change:.2e} (scenario {index})")


if __name__ == "__main__":
    main()
