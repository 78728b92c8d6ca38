#!/usr/bin/env python3
"""Lists the import cycles between the files of each crate of the workspace.

A file `src/a/b.rs` (or `src/a/b/mod.rs`) is module `a::b`; it uses module `m` when it
names `crate::m...` (in a `use` or a path) or `super::...` resolved from where it stands.
A reference to an item of a module counts as a use of that module's file. Tests
(`tests.rs`, `#[cfg(test)]` modules at a file's end) are left out: they may use anything.
A file's own submodules (`mod x;`, paths relative to it) are its own, not edges: a folder
of one concept (`free_space/`, `map_memory/`) may use its parent. Prints every cycle
(strongly connected set of files) per crate; exits 1 if there is any, unless --report,
which only prints. (On the tree before the core was layered it printed four: coverage's
ten files, protocol's delta/messages and namespace/node_watch/services, swarm-cli's
flags/out_dir.)
"""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def crates():
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps", "--locked"],
        cwd=ROOT, capture_output=True, text=True, check=True).stdout
    import json
    for p in json.loads(meta)["packages"]:
        yield p["name"], os.path.join(os.path.dirname(p["manifest_path"]), "src")


def modules(src):
    """Module path (tuple) -> file, for every .rs file under src."""
    out = {}
    for d, _, files in os.walk(src):
        for f in files:
            if not f.endswith(".rs"):
                continue
            rel = os.path.relpath(os.path.join(d, f), src)[:-3].split(os.sep)
            if rel[-1] == "mod":
                rel = rel[:-1]
            if rel in (["lib"], ["main"]):
                rel = []
            if rel and rel[-1] == "tests":
                continue  # test modules may use anything
            if "bin" in rel[:1]:
                continue
            out[tuple(rel)] = os.path.join(d, f)
    return out


def code(path):
    text = open(path, encoding="utf-8").read()
    # Leave out a trailing #[cfg(test)] module and comments.
    cut = text.find("#[cfg(test)]\nmod tests")
    if cut >= 0:
        text = text[:cut]
    text = re.sub(r"//[^\n]*", "", text)
    return text


def paths_used(text):
    """Every `crate::a::b` and `super::a` path, with `use` groups expanded one level."""
    found = []
    for m in re.finditer(r"\b(crate|super(?:::super)*)((?:::\w+)*)(::\{([^}]*)\})?", text):
        head, rest, group = m.group(1), m.group(2), m.group(4)
        base = [head] + [p for p in rest.split("::") if p]
        if group is None:
            found.append(base)
        else:
            for item in group.split(","):
                item = item.strip().split(" as ")[0].strip()
                if item and item != "self":
                    found.append(base + [p for p in item.split("::") if p and p != "*"])
                elif item == "self":
                    found.append(base)
    return found


def resolve(here, path, mods):
    """The module (file) a path names, from module `here`."""
    if path[0] == "crate":
        parts = path[1:]
    else:
        ups = path[0].count("super")
        # A file's own module is `here`; super of it is its parent.
        parts = list(here[: max(0, len(here) - ups)]) + path[1:]
    best = None
    for k in range(len(parts), 0, -1):
        if tuple(parts[:k]) in mods:
            best = tuple(parts[:k])
            break
    return best


def cycles(mods):
    graph = {m: set() for m in mods}
    for m, f in mods.items():
        for p in paths_used(code(f)):
            t = resolve(m, p, mods)
            if t is not None and t != m and t != ():
                graph[m].add(t)
    # Tarjan's strongly connected components.
    index, low, stack, on, sccs, n = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = n[0]
        n[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                sccs.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in graph:
        if v not in index:
            visit(v)
    return sccs


def main():
    report = "--report" in sys.argv
    bad = 0
    for name, src in sorted(crates()):
        if not os.path.isdir(src):
            continue
        for comp in cycles(modules(src)):
            bad += 1
            print(f"{name}: " + " <-> ".join("::".join(m) or "lib" for m in comp))
    if bad == 0:
        print("no import cycle between the files of any crate")
    sys.exit(1 if bad and not report else 0)


main()
