#!/usr/bin/env bash
# Offline validation of deploy/: the Kubernetes manifests against the Kubernetes JSON schemas,
# the Compose file against the Compose schema, and the settings they must agree on.
#
#   - deploy/k8s/*.yaml (but kustomization.yaml): kubernetes-validate 1.37.0 from PyPI, in a
#     private venv. The package ships the Kubernetes OpenAPI schemas of 1.25 to 1.37, so no
#     network is needed once it is installed; --strict rejects unknown fields (a misspelt
#     readOnlyRootFilesystem fails). Checked against 1.30 and 1.37.
#   - deploy/compose.yaml: `docker-compose config -q` of Debian's docker-compose 1.29.2, which
#     validates the file against the Compose Specification schema it ships (compose_spec.json)
#     and rejects unknown options. No Docker engine is needed.
#   - with the venv's PyYAML: kustomization.yaml lists every manifest; every HEAD_IMPACT_*
#     variable names a key of config/default.toml; the stop grace (terminationGracePeriodSeconds
#     less the preStop sleep, the Compose stop_grace_period, the Dockerfile's `docker stop -t`)
#     is longer than server.request_timeout_ms; the pods run as the Dockerfile's uid 10001.
#
#   scripts/check-manifests.sh
set -euo pipefail
cd "$(dirname "$0")/.."

venv="${TMPDIR:-/tmp}/head-impact-manifests-venv"
if [ ! -x "$venv/bin/kubernetes-validate" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check 'kubernetes-validate==1.37.0'
fi
if ! command -v docker-compose >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=300 \
    --no-install-recommends docker-compose >/dev/null
fi

manifests=()
for file in deploy/k8s/*.yaml; do
  [ "$(basename "$file")" = kustomization.yaml ] || manifests+=("$file")
done
for version in 1.30.0 1.37.0; do
  "$venv/bin/kubernetes-validate" --strict --quiet -k "$version" "${manifests[@]}"
done
echo "check-manifests: ${manifests[*]}: valid (kubernetes-validate --strict, Kubernetes 1.30 and 1.37)"

docker-compose --project-directory deploy -f deploy/compose.yaml config --quiet
echo "check-manifests: deploy/compose.yaml: valid ($(docker-compose version --short) config)"

"$venv/bin/python" - <<'EOF'
import os, re, sys, tomllib, yaml

problems = []
def check(ok, message):
    if not ok:
        problems.append(message)

with open("config/default.toml", "rb") as f:
    defaults = tomllib.load(f)
known = {f"HEAD_IMPACT_{section.upper()}__{key.upper()}"
         for section, keys in defaults.items() for key in keys}
timeout_s = defaults["server"]["request_timeout_ms"] / 1000

def env_names(names, where):
    for name in names:
        if name.startswith("HEAD_IMPACT_"):
            check(name in known,
                  f"{where}: {name} names no key of config/default.toml")

docs = {}
for name in sorted(os.listdir("deploy/k8s")):
    with open(f"deploy/k8s/{name}") as f:
        docs[name] = [d for d in yaml.safe_load_all(f) if d]

kustomization = docs.pop("kustomization.yaml")[0]
check(sorted(kustomization["resources"]) == sorted(docs),
      f"kustomization.yaml lists {kustomization['resources']}, deploy/k8s holds {sorted(docs)}")

for name, objects in docs.items():
    for obj in objects:
        if obj["kind"] != "Deployment":
            continue
        where = f"{name}: {obj['metadata']['name']}"
        pod = obj["spec"]["template"]["spec"]
        check(pod.get("enableServiceLinks") is False,
              f"{where}: enableServiceLinks must be false (HEAD_IMPACT_* service variables)")
        check(pod["securityContext"].get("runAsNonRoot") is True, f"{where}: runAsNonRoot")
        for c in pod["containers"]:
            sc = c["securityContext"]
            check(sc.get("readOnlyRootFilesystem") is True, f"{where}: readOnlyRootFilesystem")
            check(sc.get("allowPrivilegeEscalation") is False, f"{where}: allowPrivilegeEscalation")
            check(sc.get("capabilities", {}).get("drop") == ["ALL"], f"{where}: drop ALL")
            check("limits" in c.get("resources", {}), f"{where}: resource limits")
        if obj["metadata"]["name"] != "head-impact":
            continue
        check(pod["securityContext"].get("runAsUser") == 10001, f"{where}: runAsUser 10001")
        (c,) = pod["containers"]
        env = {e["name"]: e.get("value") for e in c.get("env", [])}
        env_names(env, where)
        check("HEAD_IMPACT_CACHE__REDIS_URL" in env, f"{where}: HEAD_IMPACT_CACHE__REDIS_URL")
        timeout = int(env.get("HEAD_IMPACT_SERVER__REQUEST_TIMEOUT_MS", timeout_s * 1000)) / 1000
        pre_stop = c.get("lifecycle", {}).get("preStop", {}).get("exec", {}).get("command", [])
        sleep = int(pre_stop[1]) if pre_stop[:1] == ["sleep"] else 0
        grace = pod.get("terminationGracePeriodSeconds", 30)
        check(grace - sleep > timeout,
              f"{where}: terminationGracePeriodSeconds {grace} - preStop {sleep} s <= timeout {timeout} s")
        for probe in ("readinessProbe", "livenessProbe"):
            check(c.get(probe, {}).get("httpGet", {}).get("path") == "/health", f"{where}: {probe} /health")

with open("deploy/compose.yaml") as f:
    compose = yaml.safe_load(f)
def seconds(text):
    return sum(int(n) * {"h": 3600, "m": 60, "s": 1}[u] for n, u in re.findall(r"(\d+)([hms])", text))
for name, service in compose["services"].items():
    if not name.startswith("head-impact-") or name == "head-impact-redis":
        continue
    env = service.get("environment", {})
    env_names(env, f"compose.yaml: {name}")
    timeout = int(env.get("HEAD_IMPACT_SERVER__REQUEST_TIMEOUT_MS", timeout_s * 1000)) / 1000
    check(seconds(service.get("stop_grace_period", "10s")) > timeout,
          f"compose.yaml: {name}: stop_grace_period <= the request timeout {timeout} s")
    check(service.get("read_only") is True and service.get("cap_drop") == ["ALL"],
          f"compose.yaml: {name}: read_only and cap_drop ALL")

dockerfile = open("Dockerfile").read()
stop = re.search(r"docker stop -t (\d+)", dockerfile)
check(stop is not None and int(stop.group(1)) > timeout_s,
      f"Dockerfile: its `docker stop -t N` must exceed the request timeout {timeout_s} s")
check("USER 10001:10001" in dockerfile, "Dockerfile: USER 10001:10001")

if problems:
    print("check-manifests: FAIL\n  " + "\n  ".join(problems), file=sys.stderr)
    sys.exit(1)
print("check-manifests: stop grace, uid, environment and security settings agree")
EOF
