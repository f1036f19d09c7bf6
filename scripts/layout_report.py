#!/usr/bin/env python3
"""The counts issue 15 asks for, measured on src/:

  scripts/layout_report.py [SRC]      (default: src)

- method-name literals outside the registry (src/placement/method.rs): string literals
  that are a method's name, or a comma-separated list of names, minus the uses listed
  in NOT_METHODS (the same word meaning something else) with why;
- imports of indicatif or clap below src/cli (and main.rs);
- circles between folders and inside them (scripts/module_graph.py);
- the largest files.
"""
import os
import re
import subprocess
import sys

src = sys.argv[1] if len(sys.argv) > 1 else "src"
METHODS = ["open", "height", "room", "obj", "class", "fmm", "dp", "dp+obj", "human"]
REGISTRY = os.path.join(src, "placement", "method.rs")
# (file below src, word): the same word, not a method.
NOT_METHODS = {
    ("model/model_file.rs", "height"): "Eq. 1's height term in the model file",
    ("evaluation/table1.rs", "height"): "Table 1's height metric",
    ("report/scene_json.rs", "height"): "a surface's height field",
    ("cloud/intrinsics_files.rs", "height"): "an image's height",
    ("cloud/rgbd.rs", "height"): "an image's height",
    ("cli/inspect_text.rs", "open"): "inspect's open-area column",
    ("cli/inspect_text.rs", "height"): "inspect's height column",
}
# A literal naming an RNG stream (`rng::stream(seed, "room", k)`, `run.child("fmm", r)`,
# a sampler's `CHAIN_STAGE`) names a stream, and renaming it would change every draw
# from it.
STREAM = re.compile(r"rng::stream\(|\.child\(|CHAIN_STAGE")
LIT = re.compile(r'"((?:[^"\\]|\\.)*)"')


def rs_files():
    for d, _, fs in os.walk(src):
        for f in sorted(fs):
            if f.endswith(".rs"):
                yield os.path.join(d, f)


def is_method_literal(text):
    parts = [p.strip() for p in text.split(",")]
    return bool(parts) and all(p in METHODS for p in parts)


literals, allowed = [], []
for path in rs_files():
    if os.path.exists(REGISTRY) and os.path.samefile(path, REGISTRY):
        continue
    rel = os.path.relpath(path, src)
    for n, line in enumerate(open(path), 1):
        code = line.split("//")[0] if not line.lstrip().startswith("//") else ""
        for m in LIT.finditer(code):
            if not is_method_literal(m.group(1)):
                continue
            why = NOT_METHODS.get((rel, m.group(1)))
            if why is None and STREAM.search(code):
                why = "an RNG stream's name"
            (allowed if why else literals).append((rel, n, m.group(1), why))

print(f"method-name literals outside {os.path.relpath(REGISTRY, src)}: {len(literals)}")
for rel, n, lit, _ in literals:
    print(f"  {rel}:{n}: \"{lit}\"")
print(f"  (not methods, not counted: {len(allowed)})")
for rel, n, lit, why in allowed:
    print(f"    {rel}:{n}: \"{lit}\": {why}")

below = []
for path in rs_files():
    rel = os.path.relpath(path, src)
    if rel.startswith("cli" + os.sep) or rel == "main.rs":
        continue
    for n, line in enumerate(open(path), 1):
        if re.search(r"\b(indicatif|clap)::", line) and not line.lstrip().startswith("//"):
            below.append(f"{rel}:{n}")
print(f"indicatif or clap below cli/: {len(below)}")
for b in below:
    print("  " + b)

graph = subprocess.run(
    [sys.executable, os.path.join(os.path.dirname(__file__), "module_graph.py"), src],
    capture_output=True, text=True, check=True,
).stdout
print(graph.rstrip())

sizes = sorted(
    ((sum(1 for _ in open(p)), os.path.relpath(p, src)) for p in rs_files()), reverse=True
)
print("largest files: " + ", ".join(f"{r} {n}" for n, r in sizes[:3]))
