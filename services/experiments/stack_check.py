#!/usr/bin/python3
"""Checks that a run of the distributed stack equals the in-process run of its seed.

  stack_check.py STACK_DIR REFERENCE_RUN_DIR

STACK_DIR is the output folder of `deploy/iac-stack run`; its recording is
read either as the recorder's JSON lines (<run-id>.jsonl) or, for an MCAP
recording, through `iac-tool export FILE --runner-layout DIR` when that tool
is built. REFERENCE_RUN_DIR holds the in-process run's trace.csv (iac-run or
iac-experiment, same config and seed, at least as many steps). Every step's
SM(t) and S(t+1) must be equal as float32, bit for bit. Exit 0 if so, 1 with
the first difference otherwise.
"""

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


def read_reference(run_dir):
    with open(os.path.join(run_dir, "trace.csv")) as f:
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
        subprocess.run([tool, "export", mcaps[-1], "--runner-layout", layout], check=True)
        return read_reference(layout), mcaps[-1]
    sys.exit(f"stack_check.py: no recording (*.jsonl, or *.mcap with iac-tool) in {stack_dir}")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    stack, path = read_stack(sys.argv[1])
    ref = read_reference(sys.argv[2])
    if not stack:
        sys.exit(f"stack_check.py: {path}: no transition recorded")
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
