#!/usr/bin/python3
"""ctest figures_test: figures.py's Fig. 5 draws the split tree as a tree, and --out is honoured.

  figures_test.py FIGURES.PY

- split_tree() lays out a hand-worked tree of two splits (the leaves top to bottom, each parent
  midway between its children, each region from its split to its own or to the end) and one of a
  partial trace (the parent split before the trace began is a root).
- fig5 of a hand-made runner folder draws that tree: its SVG has a line for each region
  (split-tree-region-R) and one from each parent to each child (split-tree-edge-P-C), exactly.
- figures.py all RECORDING --out DIR writes nothing outside DIR: the recording's runner layout
  (from iac-tool export, here a stand-in on PATH) goes into DIR/<name>-runner-layout, the figures
  into DIR.
Exits 77 (ctest SKIP) when /usr/bin/python3 has no matplotlib or numpy.
"""

import importlib.util
import os
import re
import subprocess
import sys
import tempfile

FIGURES = os.path.abspath(sys.argv[1])
try:
    import matplotlib  # noqa: F401
    import numpy  # noqa: F401
except ImportError as e:
    print(f"SKIP: {e}")
    sys.exit(77)

spec = importlib.util.spec_from_file_location("figures", FIGURES)
figures = importlib.util.module_from_spec(spec)
spec.loader.exec_module(figures)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print(f"FAIL: {what}")


# ---- the layout, hand-worked: 0 splits into 1, 2 at step 10; 1 into 3, 4 at step 20.
if not hasattr(figures, "split_tree"):
    check(False, "figures.py has no split_tree")
else:
    nodes, edges = figures.split_tree([(10, 0, 1, 2), (20, 1, 3, 4)], 30)
    check(nodes == {0: (0.0, 10.0, 1.25), 1: (10.0, 20.0, 0.5), 2: (10.0, 30.0, 2.0),
                    3: (20.0, 30.0, 0.0), 4: (20.0, 30.0, 1.0)}, f"split_tree nodes {nodes}")
    check(edges == [(0, 1, 10), (0, 2, 10), (1, 3, 20), (1, 4, 20)], f"split_tree edges {edges}")
    # A partial trace: region 5 was made before it began, then split at 40.
    nodes, edges = figures.split_tree([(40, 5, 7, 8)], 50)
    check(nodes == {5: (0.0, 40.0, 0.5), 7: (40.0, 50.0, 0.0), 8: (40.0, 50.0, 1.0)},
          f"split_tree of a partial trace {nodes}")
    check(figures.split_tree([], 9) == ({0: (0.0, 9.0, 0.0)}, []), "split_tree without a split")


# ---- a runner folder of 30 steps, two splits, as iac-run writes it.
work = tempfile.mkdtemp(prefix="figures_test_")
run = os.path.join(work, "run")
os.makedirs(run)
with open(os.path.join(run, "trace.csv"), "w") as f:
    f.write("step,region,error,zone\n")
    for t in range(30):
        region = 0 if t < 10 else (1 if t % 2 else 2) if t < 20 else (3, 4, 2)[t % 3]
        f.write(f"{t},{region},{0.1 / (t + 1)},{t % 3}\n")
with open(os.path.join(run, "splits.csv"), "w") as f:
    f.write("step,parent,left,right,dim,cut,left_count,right_count\n")
    f.write("9,0,1,2,2,0.5,5,5\n19,1,3,4,0,0.25,3,2\n")

out = os.path.join(work, "fig")
r = subprocess.run(["/usr/bin/python3", FIGURES, "fig5", run, "--out", out], capture_output=True, text=True)
check(r.returncode == 0, f"fig5 exit {r.returncode}: {r.stderr}")
svg_path = os.path.join(out, "fig5_region_errors.svg")
svg = open(svg_path).read() if os.path.exists(svg_path) else ""
ids = set(re.findall(r'id="(split-tree-[a-z]+-[0-9-]+)"', svg))
want = {f"split-tree-region-{r}" for r in range(5)} | {
    "split-tree-edge-0-1", "split-tree-edge-0-2", "split-tree-edge-1-3", "split-tree-edge-1-4"}
check(ids == want, f"fig5's tree: {sorted(ids)}, want {sorted(want)}")

# ---- --out with a recording: nothing beside it.
rec_dir = os.path.join(work, "recordings")
os.makedirs(rec_dir)
rec = os.path.join(rec_dir, "stack-1.mcap")
open(rec, "wb").write(b"\x89MCAP0\r\n")
bin_dir = os.path.join(work, "bin")
os.makedirs(bin_dir)
tool = os.path.join(bin_dir, "iac-tool")
with open(tool, "w") as f:  # iac-tool export FILE --runner-layout DIR, from the folder above
    f.write(f'#!/bin/sh\n[ "$1 $3" = "export --runner-layout" ] || exit 2\n'
            f'mkdir -p "$4" && cp {run}/trace.csv {run}/splits.csv "$4"/\n')
os.chmod(tool, 0o755)
out2 = os.path.join(work, "out2")
env = dict(os.environ, PATH=bin_dir + os.pathsep + os.environ.get("PATH", ""))
r = subprocess.run(["/usr/bin/python3", FIGURES, "all", rec, "--out", out2], capture_output=True, text=True,
                   env=env)
check(r.returncode == 0, f"all RECORDING --out: exit {r.returncode}: {r.stderr}")
check(os.listdir(rec_dir) == ["stack-1.mcap"], f"written beside the recording: {os.listdir(rec_dir)}")
check(os.path.isfile(os.path.join(out2, "stack-1-runner-layout", "trace.csv")),
      "no runner layout in --out")
for name in ("fig4_zone_shares", "fig5_region_errors"):
    for ext in ("png", "svg"):
        check(os.path.isfile(os.path.join(out2, f"{name}.{ext}")), f"no {name}.{ext} in --out")

if failures:
    print(f"{len(failures)} check(s) failed (files in {work})")
    sys.exit(1)
subprocess.run(["rm", "-rf", work])
print("figures_test: ok")
