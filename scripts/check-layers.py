#!/usr/bin/env python3
"""Checks that the crate's layers import one way and that no two files import each other.

Layers, lowest first: math (imports nothing of the crate), domain, solver, severity, contract,
plot, service, config and telemetry, engine (what every entry point shares: cache, permits,
jobs, streams; no HTTP), api (HTTP only), main and cli (the binary's subcommands, beside main).
Severity may not import solver, the cli may not import api, and the engine may name neither
axum nor http. A file imports another when it names a path into it
(`use crate::a::b`, `crate::a::b::Item`, `super::b`); a path through a folder's re-export
(`crate::domain::Scenario`) counts as an import of the file that defines the item. Exits 1 and
lists every upward import and every cycle between files.
"""
import re
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "src"
RANK = {"math": 0, "domain": 1, "solver": 2, "severity": 3, "contract": 4, "plot": 5,
        "service": 6, "config": 7, "telemetry": 7, "engine": 8, "api": 9, "lib": 10, "main": 11,
        "cli": 11}
FORBIDDEN = {("severity", "solver"), ("cli", "api")}


def module_of(path):
    parts = path.relative_to(SRC).with_suffix("").parts
    if parts[-1] == "mod":
        parts = parts[:-1]
    return list(parts)


def file_of(parts):
    """The file of module path `parts` (a list of names), or None."""
    base = SRC.joinpath(*parts)
    for candidate in (base.with_suffix(".rs"), base / "mod.rs"):
        if candidate.exists():
            return candidate
    return None


def strip(text):
    text = re.sub(r"//[^\n]*", "", text)
    return re.sub(r"#\[cfg\(test\)\]\s*mod tests \{.*", "", text, flags=re.S)


def reexport(folder_file, item):
    """The submodule of a folder's mod.rs that `pub use`s `item`, if any."""
    text = strip(folder_file.read_text())
    for sub, names in re.findall(r"pub use (\w+)::\{?([\w\s,:{}]*)\}?;", text):
        if re.search(rf"\b{item}\b", names):
            return sub
    return None


def resolve(parts):
    """The file a path (module names then maybe an item) lands in."""
    for cut in range(len(parts), 0, -1):
        found = file_of(parts[:cut])
        if found:
            if cut < len(parts) and found.name == "mod.rs":
                sub = reexport(found, parts[cut])
                if sub and file_of(parts[:cut] + [sub]):
                    return file_of(parts[:cut] + [sub])
            return found
    return None


def imports(path):
    me = module_of(path)
    text = strip(path.read_text())
    out = set()
    paths = []
    for group in re.findall(r"\buse\s+([^;]+);", text):
        prefix = re.match(r"([\w:]+)::\{", group)
        if prefix:
            inner = group[len(prefix.group(0)):]
            for name in re.findall(r"(\w+(?:::\w+)*)", inner):
                paths.append(prefix.group(1) + "::" + name)
        else:
            paths.append(group.split(" as ")[0].strip())
    paths += re.findall(r"\b((?:crate|super)(?:::\w+)+)", text)
    for p in paths:
        names = p.split("::")
        if names[0] == "crate":
            target = names[1:]
        elif names[0] == "super":
            base = me[:-1] if path.name != "mod.rs" else me[:-1]
            if path.name == "mod.rs":
                base = me[:-1]
            else:
                base = me[:-1]
            target = base + names[1:]
        else:
            continue
        found = resolve(target) if target else None
        if found and found != path:
            out.add(found)
    return out


def layer(path):
    parts = module_of(path)
    return parts[0] if parts else "lib"


HTTP_CRATES = re.compile(r"\b(axum|hyper|hyper_util|tower|tower_http|http|http_body|http_body_util)::")


def main():
    files = sorted(SRC.rglob("*.rs"))
    graph = {f: imports(f) for f in files}
    faults = []
    for f in files:
        if layer(f) == "engine" and HTTP_CRATES.search(strip(f.read_text())):
            faults.append(f"{f.relative_to(SRC)} names an HTTP crate (the engine knows no HTTP)")
        # The binary's subcommands name the library by its crate name.
        if layer(f) == "cli" and re.search(r"\bhead_impact::api\b", strip(f.read_text())):
            faults.append(f"{f.relative_to(SRC)} imports the HTTP layer (the cli runs on the engine)")
    for f, targets in graph.items():
        for t in targets:
            a, b = layer(f), layer(t)
            if (a, b) in FORBIDDEN or RANK.get(b, 0) > RANK.get(a, 0):
                faults.append(f"{f.relative_to(SRC)} imports {t.relative_to(SRC)} (layer {b} above {a})")
            if f in graph.get(t, ()) and str(f) < str(t):
                faults.append(f"{f.relative_to(SRC)} and {t.relative_to(SRC)} import each other")
    # Longer cycles among files.
    state = {}

    def visit(f, stack):
        state[f] = 1
        for t in graph[f]:
            if state.get(t) == 1:
                cycle = stack[stack.index(t):] + [t]
                if len(cycle) > 3:
                    faults.append("cycle: " + " -> ".join(str(c.relative_to(SRC)) for c in cycle))
            elif t not in state:
                visit(t, stack + [t])
        state[f] = 2

    for f in files:
        if f not in state:
            visit(f, [f])
    for fault in faults:
        print(fault)
    print(f"check-layers: {len(files)} files, {sum(map(len, graph.values()))} imports, {len(faults)} faults")
    return 1 if faults else 0


if __name__ == "__main__":
    sys.exit(main())
