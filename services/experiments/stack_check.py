#!/usr/bin/python3
"""Checks that a run of the distributed stack equals the in-process run of its seed.

  stack_check.py STACK_DIR REFERENCE_RUN_DIR

STACK_DIR is the output folder of `deploy/iac-stack run`; its recording is
read either as the recorder's JSON lines (<run-id>.jsonl) or, for an MCAP
recording, through `iac-tool export FILE --runner-layout DIR` when that tool
is built. REFERENCE_RUN_DIR holds the in-process run's trace.csv (iac-run or
iac-experiment, same config and seed, at least as many steps). Every step's
SM(t) and S(t+1) must be equal as float32, bit for bit. Exit status
(docs/cli.md): 0 if so, 1 with the first difference otherwise (or when
iac-tool fails), 2 for a bad command line or a folder without what it needs.
"""

import argparse
import csv
import glob
import json
import os
import shutil
import struct
import subprocess
import sys


def f32(x):
    return struct.unpack("f", struct.pack("f", float(x)))[0]


def usage_error(what):
    print(f"stack_check.py: error: {what}", file=sys.stderr)
    sys.exit(2)


def read_reference(run_dir):
    path = os.path.join(run_dir, "trace.csv")
    if not os.path.isfile(path):
        usage_error(f"{path}: no such file (a runner output folder has trace.csv)")
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        sm_cols = [i for i, h in enumerate(header) if h.startswith("m_") or h.startswith("s_")]
        nx_cols = [i for i, h in enumerate(header) if h.startswith("next_")]
        rows = {}
        for row in r:
            if len(row) != len(header):
                break
            rows[int(row[0])] = ([f32(row[i]) for i in sm_cols], [f32(row[i]) for i in nx_cols])
    return rows


def read_stack(stack_dir):
    files = sorted(glob.glob(os.path.join(stack_dir, "*.jsonl")))
    if files:
        out = {}
        with open(files[-1], "rb") as f:
            for raw in f:
                try:
                    rec = json.loads(raw)
                except ValueError:
                    continue
                if rec.get("topic") == "iac/transition":
                    s = rec["sample"]
                    out[int(s["step"])] = ([f32(v) for v in s["sm"]], [f32(v) for v in s["s_next"]])
        return out, files[-1]
    mcaps = sorted(glob.glob(os.path.join(stack_dir, "*.mcap")))
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    tool = shutil.which("iac-tool") or os.path.join(root, "build", "services", "iac-tool")
    if mcaps and os.path.exists(tool):
        layout = os.path.join(stack_dir, "runner-layout")
        r = subprocess.run([tool, "export", mcaps[-1], "--runner-layout", layout])
        if r.returncode != 0:
            print(f"stack_check.py: error: iac-tool export {mcaps[-1]} failed (exit {r.returncode})",
                  file=sys.stderr)
            sys.exit(1)
        return read_reference(layout), mcaps[-1]
    usage_error(f"no recording (*.jsonl, or *.mcap with iac-tool) in {stack_dir}")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="stack_check.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("stack_dir", metavar="STACK_DIR")
    ap.add_argument("reference", metavar="REFERENCE_RUN_DIR")
    a = ap.parse_args(argv)
    stack, path = read_stack(a.stack_dir)
    ref = read_reference(a.reference)
    if not stack:
        print(f"stack_check.py: error: {path}: no transition recorded", file=sys.stderr)
        return 1
    for step in sorted(stack):
        if step not in ref:
            print(f"stack_check: step {step} of the stack is beyond the reference run ({len(ref)} steps)")
            return 1
        if stack[step] != ref[step]:
            print(f"stack_check: step {step} differs: stack {stack[step]} vs in-process {ref[step]}")
            return 1
    missing = [s for s in range(max(stack) + 1) if s not in stack]
    if missing:
        print(f"stack_check: {len(missing)} steps missing from the recording, first {missing[0]}")
        return 1
    print(f"stack_check: the stack's {len(stack)} steps ({path}) equal the in-process run, "
          "SM(t) and S(t+1) bit for bit as float32")
    return 0


if __name__ == "__main__":
    sys.exit(main())
