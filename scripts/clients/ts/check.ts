// A typed TypeScript client of the served document: openapi-fetch with the types that
// openapi-typescript generated from it (./schema.ts, written by scripts/client-check.sh).
// Compiled with `tsc --strict`; the file has no type casts and no escape to the unchecked type
// (the script greps for both), so every field read below is checked against the document.
//
//   node check.js BASE_URL tests/data/impact_cases.json
//
// 1. POST /impact with the first reference case: `peak_force` within 1e-12 (relative) of the
//    reference figure, and `warnings` holding the code `shock_stage_only` (every shells answer
//    has it: its pulse is the shock stage only).
// 2. POST /impact/batch with that case and a copy whose contact.gamma is 1.5 (outside (0, 1]):
//    item 0 is solved (its `result.peak_force` matches too), item 1 has a 422 `problem` that
//    names contact.gamma. The union of the two item shapes is narrowed with `'result' in item`.
// 3. POST /impact with `"model": "rigid"` and both bodies written as the generated
//    RigidBodyParameters (the rigid form of BodyParameters' oneOf): `peak_force` and
//    `contact_duration` within 1e-12 (relative) of the server's figures for README's rigid
//    example, `separation.restitution` present, and `derived` narrowed to the rigid form
//    (RigidDerivedResponse, by `'reduced_mass' in derived`) with reduced_mass = M1 M2 / (M1 + M2).
// Exits 1 on any mismatch, printing each one.
import { readFileSync } from "node:fs";
import { isDeepStrictEqual } from "node:util";
import createClient from "openapi-fetch";
import type { components, paths } from "./schema.js";

type ImpactRequest = components["schemas"]["ImpactRequest"];
type RigidBodyParameters = components["schemas"]["RigidBodyParameters"];

const [baseUrl, casesPath] = process.argv.slice(2);
if (baseUrl === undefined || casesPath === undefined) {
  console.error("usage: node check.js BASE_URL IMPACT_CASES_JSON");
  process.exit(2);
}

const failures: string[] = [];
function fail(message: string): void {
  failures.push(message);
  console.error(`ts-client: FAIL ${message}`);
}

// The first case of tests/data/impact_cases.json, written out so that tsc checks it against the
// generated ImpactRequest type; compared with the file below so that the two cannot drift apart.
const request: ImpactRequest = {
  head: {
    radius: 0.08,
    thickness: 0.007,
    density: 1900,
    youngs_modulus: 6500000000.0,
    poisson_ratio: 0.22,
    velocity: 0.0,
  },
  impactor: {
    radius: 0.08,
    thickness: 0.007,
    density: 1900,
    youngs_modulus: 6500000000.0,
    poisson_ratio: 0.22,
    velocity: 3.0,
  },
  contact: {
    radius: 0.012,
    e0: 5025000000.0,
    e_inf: 5690000000.0,
    gamma: 0.6,
    tau_eps: 1e-6,
  },
};

function isObject(value: unknown): value is object {
  return typeof value === "object" && value !== null;
}

// The reference file, read with `in` narrowing from `unknown` (each key is checked before use).
const reference: unknown = JSON.parse(readFileSync(casesPath, "utf8"));
const cases: unknown = isObject(reference) && "cases" in reference ? reference.cases : undefined;
const caseList: unknown[] = Array.isArray(cases) ? cases : [];
const firstCase: unknown = caseList[0];
const caseRequest: unknown = isObject(firstCase) && "request" in firstCase ? firstCase.request : undefined;
const expected: unknown = isObject(firstCase) && "expect" in firstCase ? firstCase.expect : undefined;
const expectedPeak: unknown = isObject(expected) && "peak_force" in expected ? expected.peak_force : undefined;
if (!isDeepStrictEqual(caseRequest, request)) {
  fail(`the embedded request is not cases[0].request of ${casesPath}`);
}
if (typeof expectedPeak !== "number") {
  console.error(`ts-client: FAIL ${casesPath} has no cases[0].expect.peak_force number`);
  process.exit(1);
}
const referencePeak: number = expectedPeak;

function checkPeak(what: string, got: number): void {
  const relative = Math.abs(got - referencePeak) / Math.abs(referencePeak);
  if (!(relative <= 1e-12)) {
    fail(`${what}: peak_force ${got}, reference ${referencePeak} (relative error ${relative})`);
  } else {
    console.log(`ts-client: ${what}: peak_force ${got} (relative error ${relative.toExponential(1)})`);
  }
}

const client = createClient<paths>({ baseUrl });

// 1. POST /impact
{
  const { data, error, response } = await client.POST("/impact", { body: request });
  if (data === undefined) {
    fail(`POST /impact: status ${response.status}: ${JSON.stringify(error)}`);
  } else {
    checkPeak("POST /impact", data.peak_force);
    const codes = (data.warnings ?? []).map((w) => w.code);
    if (!codes.includes("shock_stage_only")) {
      fail(`POST /impact: warnings [${codes.join(", ")}] lack shock_stage_only`);
    } else {
      console.log(`ts-client: POST /impact: warnings [${codes.join(", ")}]`);
    }
  }
}

// 2. POST /impact/batch
{
  const invalid: ImpactRequest = { ...request, contact: { ...request.contact, gamma: 1.5 } };
  const { data, error, response } = await client.POST("/impact/batch", { body: [request, invalid] });
  if (data === undefined) {
    fail(`POST /impact/batch: status ${response.status}: ${JSON.stringify(error)}`);
  } else if (data.length !== 2) {
    fail(`POST /impact/batch: ${data.length} items, expected 2`);
  } else {
    let position = 0;
    for (const item of data) {
      if (item.index !== position) {
        fail(`POST /impact/batch: item ${position} has index ${item.index}`);
      }
      if ("result" in item) {
        if (position === 0) {
          checkPeak("POST /impact/batch item 0", item.result.peak_force);
        } else {
          fail(`POST /impact/batch: item ${position} (gamma 1.5) was solved: peak_force ${item.result.peak_force}`);
        }
      } else {
        const problem = item.problem;
        const fields = problem.errors.map((e) => e.field);
        if (position === 0) {
          fail(`POST /impact/batch: item 0 has a problem: ${problem.status} ${problem.detail}`);
        } else if (problem.status !== 422 || !fields.includes("contact.gamma")) {
          fail(`POST /impact/batch: item 1: problem ${problem.status} on [${fields.join(", ")}], expected 422 on contact.gamma`);
        } else {
          console.log(`ts-client: POST /impact/batch item 1: problem ${problem.status} ${problem.type} on ${fields.join(", ")}`);
        }
      }
      position += 1;
    }
  }
}

// 3. POST /impact, rigid model: README's rigid example, with the figures the server answers.
{
  const head: RigidBodyParameters = { mass: 4.5, velocity: 0.0 };
  const impactor: RigidBodyParameters = { mass: 5.0, velocity: 5.0 };
  const rigid: ImpactRequest = {
    model: "rigid",
    head,
    impactor,
    contact: { radius: 0.03, e0: 400000.0, e_inf: 800000.0, gamma: 0.5, tau_eps: 0.001 },
  };
  const expectedRigid = { peak_force: 5403.550612349493, contact_duration: 0.006293235913105866 };
  const reducedMass = (head.mass * impactor.mass) / (head.mass + impactor.mass);

  function checkRelative(what: string, got: number | null | undefined, want: number): void {
    if (typeof got !== "number") {
      fail(`${what}: ${got}, expected ${want}`);
      return;
    }
    const relative = Math.abs(got - want) / Math.abs(want);
    if (!(relative <= 1e-12)) {
      fail(`${what}: ${got}, expected ${want} (relative error ${relative})`);
    } else {
      console.log(`ts-client: ${what}: ${got} (relative error ${relative.toExponential(1)})`);
    }
  }

  const { data, error, response } = await client.POST("/impact", { body: rigid });
  if (data === undefined) {
    fail(`POST /impact (rigid): status ${response.status}: ${JSON.stringify(error)}`);
  } else {
    checkRelative("POST /impact (rigid) peak_force", data.peak_force, expectedRigid.peak_force);
    checkRelative("POST /impact (rigid) contact_duration", data.contact_duration, expectedRigid.contact_duration);
    const restitution = data.separation?.restitution;
    if (typeof restitution !== "number") {
      fail(`POST /impact (rigid): no separation.restitution (separation ${JSON.stringify(data.separation)})`);
    } else {
      console.log(`ts-client: POST /impact (rigid) separation.restitution ${restitution}`);
    }
    const derived = data.derived;
    if ("reduced_mass" in derived) {
      checkRelative("POST /impact (rigid) derived.reduced_mass", derived.reduced_mass, reducedMass);
    } else {
      fail(`POST /impact (rigid): derived is the shells form: ${JSON.stringify(derived)}`);
    }
  }
}

if (failures.length > 0) {
  console.error(`ts-client: ${failures.length} failure(s)`);
  process.exit(1);
}
console.log("ts-client: all checks passed");
