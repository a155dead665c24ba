"""A Python client of the served document: the package openapi-python-client generated from it.

    python check.py --package-dir DIR --base-url URL --cases tests/data/impact_cases.json

DIR holds the generated package `head_impact_client` (see config.yaml). Checks:

0. the generated models hold no duplicate enum classes (the same members under two names of
   one field, e.g. SeverityRequestCfcType1 and SeverityRequestCfcType2Type1: what the generator
   makes of a nullable enum it sees more than once);
1. POST /impact (operation `impact`) with the first reference case: `peak_force` within 1e-12
   (relative) of the reference figure, and `warnings` holding the code
   WarningCode.SHOCK_STAGE_ONLY;
2. POST /impact/batch (operation `impact_batch`) with that case and a copy whose contact.gamma
   is 1.5: item 0 is a BatchItemSolved whose result.peak_force matches too, item 1 a
   BatchItemFailed whose 422 problem names contact.gamma;
3. POST /impact with model ModelName.RIGID and both bodies built as RigidBodyParameters (the
   rigid member of BodyParameters' oneOf), README's rigid example: `peak_force` and
   `contact_duration` within 1e-12 (relative) of the figures the server answers for it,
   `separation.restitution` present, and `derived` a RigidDerivedResponse whose reduced_mass is
   M1 M2 / (M1 + M2).

Prints each failure and exits 1 if there is any.
"""

from __future__ import annotations

import argparse
import ast
import copy
import json
import re
import sys
from collections import defaultdict
from pathlib import Path

PACKAGE = "head_impact_client"
failures: list[str] = []


def fail(message: str) -> None:
    failures.append(message)
    print(f"py-client: FAIL {message}", file=sys.stderr)


def duplicate_enums(models: Path) -> list[str]:
    """Enum classes of the generated models that repeat another's members under a name that
    differs only by the generator's `TypeN` suffixes."""
    groups: dict[tuple[str, tuple[str, ...]], list[str]] = defaultdict(list)
    for module in sorted(models.glob("*.py")):
        for node in ast.parse(module.read_text()).body:
            if not isinstance(node, ast.ClassDef):
                continue
            bases = {b.id for b in node.bases if isinstance(b, ast.Name)}
            if not bases & {"Enum", "IntEnum", "StrEnum"}:
                continue
            members = tuple(
                sorted(
                    repr(stmt.value.value)
                    for stmt in node.body
                    if isinstance(stmt, ast.Assign) and isinstance(stmt.value, ast.Constant)
                )
            )
            stem = re.sub(r"(Type\d+)+$", "", node.name)
            groups[(stem, members)].append(node.name)
    return [
        f"{', '.join(names)} (members {', '.join(members)})"
        for (_, members), names in sorted(groups.items())
        if len(names) > 1
    ]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--package-dir", required=True, type=Path)
    parser.add_argument("--base-url", required=True)
    parser.add_argument("--cases", required=True, type=Path)
    args = parser.parse_args()

    duplicates = duplicate_enums(args.package_dir / PACKAGE / "models")
    for line in duplicates:
        fail(f"duplicate enum classes in the generated models: {line}")

    sys.path.insert(0, str(args.package_dir))
    import httpx
    from head_impact_client import Client
    from head_impact_client.api.impact import impact, impact_batch
    from head_impact_client.models import (
        ContactParameters,
        ImpactRequest,
        ImpactResponse,
        ModelName,
        RigidBodyParameters,
        RigidDerivedResponse,
        Separation,
        WarningCode,
    )
    from head_impact_client.types import Unset

    try:
        from head_impact_client.models import BatchItemFailed, BatchItemSolved
    except ImportError:
        generated = sorted(p.stem for p in (args.package_dir / PACKAGE / "models").glob("batch_item*.py"))
        fail(
            "the generated models have no BatchItemSolved / BatchItemFailed (the two members of "
            f"BatchItem's oneOf need those titles); got modules {generated}"
        )
        BatchItemFailed = BatchItemSolved = None

    reference = json.loads(args.cases.read_text())
    case = reference["cases"][0]
    expected_peak = case["expect"]["peak_force"]

    def check_relative(what: str, got: object, want: float) -> None:
        if not isinstance(got, float):
            fail(f"{what}: {got!r}, not a float (expected {want!r})")
            return
        relative = abs(got - want) / abs(want)
        if not relative <= 1e-12:
            fail(f"{what}: {got!r}, expected {want!r} (relative error {relative:.3g})")
        else:
            print(f"py-client: {what}: {got!r} (relative error {relative:.1e})")

    def check_peak(what: str, got: object) -> None:
        if not isinstance(got, float):
            fail(f"{what}: peak_force is {got!r}, not a float")
            return
        relative = abs(got - expected_peak) / abs(expected_peak)
        if not relative <= 1e-12:
            fail(f"{what}: peak_force {got!r}, reference {expected_peak!r} (relative error {relative:.3g})")
        else:
            print(f"py-client: {what}: peak_force {got!r} (relative error {relative:.1e})")

    request = ImpactRequest.from_dict(case["request"])
    invalid_body = copy.deepcopy(case["request"])
    invalid_body["contact"]["gamma"] = 1.5
    invalid = ImpactRequest.from_dict(invalid_body)

    with Client(base_url=args.base_url, timeout=httpx.Timeout(30.0), raise_on_unexpected_status=True) as client:
        # 1. POST /impact
        answer = impact.sync_detailed(client=client, body=request)
        if isinstance(answer.parsed, ImpactResponse):
            check_peak("POST /impact", answer.parsed.peak_force)
            warnings = [] if isinstance(answer.parsed.warnings, Unset) else answer.parsed.warnings
            codes = [w.code for w in warnings]
            if WarningCode.SHOCK_STAGE_ONLY not in codes:
                fail(f"POST /impact: warnings {[str(c) for c in codes]} lack shock_stage_only")
            else:
                print(f"py-client: POST /impact: warnings {[str(c) for c in codes]}")
        else:
            fail(f"POST /impact: status {answer.status_code}: {answer.content[:500]!r}")

        # 2. POST /impact/batch
        answer = impact_batch.sync_detailed(client=client, body=[request, invalid])
        items = answer.parsed
        if not isinstance(items, list):
            fail(f"POST /impact/batch: status {answer.status_code}: {answer.content[:500]!r}")
        elif len(items) != 2:
            fail(f"POST /impact/batch: {len(items)} items, expected 2")
        elif BatchItemSolved is not None:
            for position, item in enumerate(items):
                if item.index != position:
                    fail(f"POST /impact/batch: item {position} has index {item.index}")
                if isinstance(item, BatchItemSolved):
                    if position == 0:
                        check_peak("POST /impact/batch item 0", item.result.peak_force)
                    else:
                        fail(f"POST /impact/batch: item {position} (gamma 1.5) was solved")
                elif isinstance(item, BatchItemFailed):
                    problem = item.problem
                    fields = [e.field for e in problem.errors]
                    if position == 0:
                        fail(f"POST /impact/batch: item 0 has a problem: {problem.status} {problem.detail}")
                    elif problem.status != 422 or "contact.gamma" not in fields:
                        fail(
                            f"POST /impact/batch: item 1: problem {problem.status} on {fields}, "
                            "expected 422 on contact.gamma"
                        )
                    else:
                        print(
                            f"py-client: POST /impact/batch item 1: problem {problem.status} "
                            f"{problem.type_} on {', '.join(fields)}"
                        )
                else:
                    fail(f"POST /impact/batch: item {position} is a {type(item).__name__}")

        # 3. POST /impact, rigid model: README's rigid example and the figures the server answers.
        head = RigidBodyParameters(mass=4.5, velocity=0.0)
        impactor = RigidBodyParameters(mass=5.0, velocity=5.0)
        rigid = ImpactRequest(
            model=ModelName.RIGID,
            head=head,
            impactor=impactor,
            contact=ContactParameters(radius=0.03, e0=400000.0, e_inf=800000.0, gamma=0.5, tau_eps=0.001),
        )
        answer = impact.sync_detailed(client=client, body=rigid)
        result = answer.parsed
        if isinstance(result, ImpactResponse):
            check_relative("POST /impact (rigid) peak_force", result.peak_force, 5403.550612349493)
            check_relative("POST /impact (rigid) contact_duration", result.contact_duration, 0.006293235913105866)
            if isinstance(result.separation, Separation) and isinstance(result.separation.restitution, float):
                print(f"py-client: POST /impact (rigid) separation.restitution {result.separation.restitution!r}")
            else:
                fail(f"POST /impact (rigid): no separation.restitution (separation {result.separation!r})")
            if isinstance(result.derived, RigidDerivedResponse):
                check_relative(
                    "POST /impact (rigid) derived.reduced_mass",
                    result.derived.reduced_mass,
                    head.mass * impactor.mass / (head.mass + impactor.mass),
                )
            else:
                fail(f"POST /impact (rigid): derived is a {type(result.derived).__name__}, not a RigidDerivedResponse")
        else:
            fail(f"POST /impact (rigid): status {answer.status_code}: {answer.content[:500]!r}")

    if failures:
        print(f"py-client: {len(failures)} failure(s)", file=sys.stderr)
        return 1
    print("py-client: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
