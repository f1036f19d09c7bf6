#!/usr/bin/env python3
"""Import circles in src/ (issue 15): which modules use which, from `use crate::..`,
`use super::..` and inline `crate::a::b` paths.

  scripts/module_graph.py [SRC]      (default: src)

Prints the circles between top-level folders (strongly connected components of the
folder graph, of two or more folders) and, inside each folder, the circles between its
files; then the counts. Exit status 0 always: it reports, it does not judge.
"""
import os
import re
import sys
from collections import defaultdict

src = sys.argv[1] if len(sys.argv) > 1 else "src"


def module_of(path):
    rel = os.path.relpath(path, src)[:-3].split(os.sep)
    if rel[-1] in ("mod", "lib", "main"):
        rel = rel[:-1]
    return tuple(rel)


files = {}
for d, _, fs in os.walk(src):
    for f in fs:
        if f.endswith(".rs"):
            p = os.path.join(d, f)
            files[module_of(p)] = p


def resolve(path):
    """The longest prefix of path that is a module with a file."""
    for n in range(len(path), 0, -1):
        if tuple(path[:n]) in files:
            return tuple(path[:n])
    return None


def expand(tree):
    """`a::{b, c::{d, e}}` -> [[a, b], [a, c, d], [a, c, e]]."""
    tree = tree.strip()
    if not tree:
        return [[]]
    i = tree.find("{")
    if i < 0:
        head = [t.strip() for t in tree.split("::") if t.strip()]
        head = [h.split(" as ")[0].strip() for h in head]
        return [head]
    prefix = [t for t in tree[:i].split("::") if t.strip()]
    body = tree[i + 1 : tree.rfind("}")]
    parts, depth, cur = [], 0, ""
    for ch in body:
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    out = []
    for part in parts:
        if part.strip():
            for tail in expand(part):
                out.append([p.strip() for p in prefix] + tail)
    return out


def strip_comments(text):
    text = re.sub(r"//[^\n]*", "", text)
    return re.sub(r"/\*.*?\*/", "", text, flags=re.S)


edges = defaultdict(set)  # module -> modules it uses
for mod, path in files.items():
    text = strip_comments(open(path).read())
    # #[cfg(test)] blocks use what tests need; they count too (a test is code).
    paths = []
    for m in re.finditer(r"\buse\s+([^;]+);", text):
        paths += expand(m.group(1))
    for m in re.finditer(r"\b((?:crate|super|self)(?:::\w+)+)", text):
        paths.append(m.group(1).split("::"))
    for p in paths:
        if not p:
            continue
        if p[0] == "crate":
            target = p[1:]
        elif p[0] in ("super", "self"):
            # `self` in a/mod.rs is a; `super` in a/b.rs or a/b/mod.rs is a.
            base = list(mod) if p[0] == "self" else list(mod[:-1])
            p = p[1:]
            while p and p[0] == "super":
                base, p = base[:-1], p[1:]
            target = base + p
        else:
            continue
        r = resolve(target)
        if r is not None and r != mod:
            edges[mod].add(r)


def sccs(nodes, succ):
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in succ.get(v, ()):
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
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(nodes):
        if v not in index:
            visit(v)
    return out


def folder(m):
    return m[0] if m else "lib"


fsucc = defaultdict(set)
why = defaultdict(list)
for a, bs in edges.items():
    for b in bs:
        fa, fb = folder(a), folder(b)
        if fa != fb:
            fsucc[fa].add(fb)
            why[(fa, fb)].append(("::".join(a), "::".join(b)))
fnodes = {folder(m) for m in files}
between = sccs(fnodes, fsucc)
print("circles between folders:", len(between))
for c in between:
    print("  " + " <-> ".join(c))
    for a in c:
        for b in c:
            if (a, b) in why:
                print(f"    {a} -> {b}: " + ", ".join(f"{x} uses {y}" for x, y in why[(a, b)][:4]))

inside = []
for f in sorted(fnodes):
    members = {m for m in files if folder(m) == f}
    succ = {m: {b for b in edges[m] if b in members} for m in members}
    for c in sccs(members, succ):
        inside.append(c)
print("circles inside folders:", len(inside))
for c in inside:
    print("  " + " <-> ".join("::".join(m) for m in c))
