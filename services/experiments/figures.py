#!/usr/bin/python3
"""The paper's figures 4, 5, 6 and 8, as PNG and SVG, from runner output folders.

Input is the runner layout of iac-run (docs/runner.md): trace.csv, splits.csv,
summary.json, and, where the run was evaluated on the f2 test set,
generalisation.csv (step,mse). `iac-tool export FILE --runner-layout DIR`
writes the same layout from a recording, so every figure can be drawn from a
recording too. iac-experiment's folders add generalisation.csv of whole
batches (policy,seed,step,mse) and peaks.csv (docs/experiments.md).

  figures.py fig4 RUN_DIR            time share per sound zone (toy room)
  figures.py fig5 RUN_DIR            <e_n(t)> of every region, with the split tree
  figures.py fig6 SOURCE...          f2 generalisation: NAME=RUN_DIR folders, or a
                                     batch generalisation.csv (mean and 10-90 % band)
  figures.py fig8 RUN_DIR            the nine playground curves, peaks shaded
  figures.py door DOOR_DIR           the door room (iac-experiment door's curves.csv):
                                     open-room test MSE and open-room share per policy
  figures.py all EXPERIMENT_DIR      every figure an iac-experiment folder supports
  figures.py all RECORDING.mcap      every figure the recorded run supports (the
                                     recording is exported with iac-tool first)
Any RUN_DIR may be a recording (*.mcap): it is turned into the runner layout by
`iac-tool export FILE --runner-layout DIR` (iac-tool from PATH or build/), DIR being
OUT/<name>-runner-layout with --out, else <name>-runner-layout next to the recording.
Options: --out DIR (default: <input>/figures; with --out nothing is written outside DIR),
--until STEP (fig4, fig5, fig8).
Exit status (docs/cli.md): 0 drawn, 1 iac-tool or matplotlib failed or missing,
2 a bad command line or an input that lacks what the figure needs.

Needs Debian's python3-matplotlib and python3-numpy for /usr/bin/python3.
"""

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    MISSING = None
except ImportError as e:  # pragma: no cover; reported after --help is handled
    MISSING = e


def usage_error(what):
    """Exits 2: the command line or its inputs are not what the figure needs."""
    print(f"figures.py: error: {what}", file=sys.stderr)
    sys.exit(2)


def failure(what):
    """Exits 1: a tool or library the figure needs failed or is missing."""
    print(f"figures.py: error: {what}", file=sys.stderr)
    sys.exit(1)

ZONE_COLOURS = ["tab:red", "tab:blue", "tab:green"]


def read_trace(run_dir):
    path = os.path.join(run_dir, "trace.csv")
    if not os.path.exists(path):
        usage_error(f"{path}: no such file (a runner output folder has trace.csv)")
    with open(path) as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [r for r in reader if len(r) == len(header)]
    if not rows:
        usage_error(f"{path}: no complete row")
    cols = {name: i for i, name in enumerate(header)}
    data = np.array(rows, dtype=float)
    return {name: data[:, i] for name, i in cols.items()}


def read_splits(run_dir):
    path = os.path.join(run_dir, "splits.csv")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def config_of(run_dir):
    path = os.path.join(run_dir, "summary.json")
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f).get("config", {})
    return {}


def trailing(x, window):
    """Share over the trailing window (t-window, t]; the first window's share before that."""
    c = np.cumsum(np.concatenate([[0.0], x]))
    out = np.empty(len(x))
    w = min(window, len(x))
    out[w - 1:] = (c[w:] - c[:-w]) / w
    out[: w - 1] = out[w - 1]
    return out


def save(fig, out_dir, name):
    os.makedirs(out_dir, exist_ok=True)
    for ext in ("png", "svg"):
        path = os.path.join(out_dir, f"{name}.{ext}")
        fig.savefig(path, dpi=120 if ext == "png" else None, bbox_inches="tight")
        print(path)
    plt.close(fig)


def fig4(run_dir, out_dir, until=None, window=250):
    t = read_trace(run_dir)
    if "zone" not in t:
        usage_error(f"{run_dir}: no 'zone' column: fig4 is for the toy room")
    n = len(t["zone"]) if until is None else min(until, len(t["zone"]))
    steps = t["step"][:n]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    styles = ["--", ":", "-"]
    for z, label in ((2, "f3 (easy)"), (1, "f2 (learnable)"), (0, "f1 (unlearnable)")):
        share = trailing((t["zone"][:n] == z).astype(float), window)
        ax.plot(steps, 100 * share, styles[z], color=ZONE_COLOURS[z], label=label)
    ax.set_xlabel("time steps")
    ax.set_ylabel(f"% of the last {window} steps")
    ax.set_ylim(0, 100)
    ax.set_title("Fig. 4: time share per sound zone")
    ax.legend(loc="upper right", fontsize=8)
    save(fig, out_dir, "fig4_zone_shares")


def fig5(run_dir, out_dir, until=None):
    t = read_trace(run_dir)
    splits = read_splits(run_dir)
    theta = int(config_of(run_dir).get("progress", {}).get("smoothing", 25))
    n = len(t["step"]) if until is None else min(until, len(t["step"]))
    by_step = {}
    for s in splits:
        by_step.setdefault(int(s["step"]), []).append(s)
    # Frequency interval of each region (SM dim 2), for its colour.
    bounds = {0: (0.0, 1.0)}
    lists = {0: []}
    curves = {0: ([], [])}
    children = []
    applied = []  # (step, parent, left, right) of each split drawn
    for i in range(n):
        r = int(t["region"][i])
        lst = lists.setdefault(r, [])
        lst.append(t["error"][i])
        del lst[:-(theta + 1)]
        xs, ys = curves.setdefault(r, ([], []))
        xs.append(t["step"][i])
        ys.append(float(np.mean(lst)))
        for s in by_step.get(int(t["step"][i]), []):
            p, left, right = int(s["parent"]), int(s["left"]), int(s["right"])
            lo, hi = bounds.get(p, (0.0, 1.0))
            if int(s["dim"]) == 2:
                bounds[left], bounds[right] = (lo, min(hi, s["cut"])), (max(lo, s["cut"]), hi)
            else:
                bounds[left] = bounds[right] = (lo, hi)
            for c in (left, right):
                lists[c] = list(lists.get(p, []))
                curves[c] = ([t["step"][i]], [curves[p][1][-1]])
                children.append((t["step"][i], curves[p][1][-1]))
            applied.append((t["step"][i], p, left, right))
    u = float(config_of(run_dir).get("toy_room", {}).get("unlearnable_share", 1 / 3))
    border = (1 + u) / 2

    def colour(r):
        lo, hi = bounds.get(r, (0, 1))
        if hi <= u + 1e-9:
            return ZONE_COLOURS[0]
        if lo >= u - 1e-9 and hi <= border + 1e-9:
            return ZONE_COLOURS[1]
        if lo >= border - 1e-9:
            return ZONE_COLOURS[2]
        return "grey"

    fig, (ax, tree_ax) = plt.subplots(2, 1, figsize=(8, 7), sharex=True,
                                      gridspec_kw={"height_ratios": [3, 2]})
    draw_split_tree(tree_ax, split_tree(applied, t["step"][n - 1] if n else 0), colour)
    for r, (xs, ys) in curves.items():
        if xs:
            ax.step(xs, np.maximum(ys, 1e-6), where="post", color=colour(r), lw=0.8)
    if children:
        cx, cy = zip(*children)
        ax.plot(cx, np.maximum(cy, 1e-6), "k.", ms=3, label="split")
    ax.set_yscale("log")
    ax.set_ylabel(r"$\langle e_n(t) \rangle$ (mean of the last %d errors)" % (theta + 1))
    ax.set_title("Fig. 5: error of every region, split tree (red f1, blue f2, green f3, grey mixed)")
    tree_ax.set_xlabel("time steps")
    save(fig, out_dir, "fig5_region_errors")


def split_tree(applied, end):
    """The region tree of the splits `applied` ((step, parent, left, right), in step order), laid
    out as a dendrogram on the time axis: {region: (born, died, y)} (a leaf dies at `end`, a
    parent at its split) and the edges [(parent, child, step)]. Leaves take y = 0, 1, ... from
    the left child down; a parent sits midway between its children."""
    kids = {p: (left, right, step) for step, p, left, right in applied}
    born = {0: 0.0}
    for step, p, left, right in applied:
        born[left] = born[right] = float(step)
    nodes, next_leaf = {}, [0.0]

    def place(r):
        if r not in kids:
            y = next_leaf[0]
            next_leaf[0] += 1
            nodes[r] = (born.get(r, 0.0), float(end), y)
            return y
        left, right, step = kids[r]
        y = (place(left) + place(right)) / 2
        nodes[r] = (born.get(r, 0.0), float(step), y)
        return y

    # The roots: region 0, or in a partial trace (a recording's step range) the parents whose
    # own making it did not see.
    made = {c for _, _, left, right in applied for c in (left, right)}
    for r in [p for _, p, _, _ in applied if p not in made] or [0]:
        if r not in nodes:
            place(r)
    edges = [(p, c, step) for step, p, left, right in applied for c in (left, right)]
    return nodes, edges


def draw_split_tree(ax, tree, colour):
    """Draws the tree of split_tree(): each region a horizontal line over its life, each split a
    line from the parent down to each child (SVG ids split-tree-region-R, split-tree-edge-P-C)."""
    nodes, edges = tree
    for r, (x0, x1, y) in nodes.items():
        ax.plot([x0, x1], [y, y], color=colour(r), lw=1.2, gid=f"split-tree-region-{r}")
    for p, c, step in edges:
        ax.plot([step, step], [nodes[p][2], nodes[c][2]], color="k", lw=0.6,
                gid=f"split-tree-edge-{p}-{c}")
    ax.set_yticks([])
    ax.invert_yaxis()
    ax.set_ylabel("split tree\n(regions)")


def fig6(sources, out_dir):
    fig, ax = plt.subplots(figsize=(8, 4))
    styles = {"IAC": ("--", "tab:orange"), "MAX": ("-", "tab:purple"), "RANDOM": (":", "tab:grey"),
              "GLOBAL_PROGRESS": ("-.", "tab:cyan")}
    for src in sources:
        if "=" in src:
            name, run_dir = src.split("=", 1)
            path = os.path.join(run_dir, "generalisation.csv")
            if not os.path.exists(path):
                usage_error(f"{path}: no such file (iac-experiment writes it beside trace.csv)")
            with open(path) as f:
                rows = list(csv.DictReader(f))
            ls, c = styles.get(name, ("-", None))
            ax.plot([float(r["step"]) for r in rows], [float(r["mse"]) for r in rows], ls, color=c, label=name)
        else:
            with open(src) as f:
                rows = list(csv.DictReader(f))
            by = {}
            for r in rows:
                by.setdefault(r["policy"], {}).setdefault(int(r["step"]), []).append(float(r["mse"]))
            for name, d in by.items():
                steps = sorted(d)
                v = [np.array(d[s]) for s in steps]
                mean = [x.mean() for x in v]
                ls, c = styles.get(name, ("-", None))
                ax.plot(steps, mean, ls, color=c, label=f"{name} (mean of {len(v[0])})")
                ax.fill_between(steps, [np.percentile(x, 10) for x in v], [np.percentile(x, 90) for x in v],
                                color=c, alpha=0.15, lw=0)
    ax.set_yscale("log")
    ax.set_xlabel("time steps")
    ax.set_ylabel("MSE on the f2 test set")
    ax.set_title("Fig. 6: generalisation in f2")
    ax.legend(fontsize=8)
    save(fig, out_dir, "fig6_generalisation")


def fig8(run_dir, out_dir, until=None):
    t = read_trace(run_dir)
    for c in ("kind", "gaze", "bite", "bash"):
        if c not in t:
            usage_error(f"{run_dir}: no '{c}' column: fig8 is for the playground")
    n = len(t["kind"]) if until is None else min(until, len(t["kind"]))
    x = t["step"][:n]
    peaks = {}
    ppath = os.path.join(run_dir, "peaks.csv")
    if os.path.exists(ppath):
        with open(ppath) as f:
            for r in csv.DictReader(f):
                peaks.setdefault(r["curve"], []).append((int(r["begin"]), int(r["end"]), r["affordant"]))
    panels = [
        ("actions, window 100", 100, [("just looking", "kind", 0, "look"), ("biting", "kind", 1, "bite"),
                                      ("bashing", "kind", 2, "bash")]),
        ("gaze, window 200", 200, [("object 1 (bitable)", "gaze", 1, "gaze_bitable"),
                                   ("object 2 (bashable)", "gaze", 2, "gaze_bashable"),
                                   ("no object", "gaze", 0, None)]),
        ("success, window 200", 200, [("successful bite", "bite", 1, "bite_success"),
                                      ("successful bash", "bash", 1, "bash_success")]),
    ]
    fig, axes = plt.subplots(8, 1, figsize=(8, 11), sharex=True)
    i = 0
    for title, window, curves in panels:
        for label, col, value, peak_key in curves:
            ax = axes[i]
            i += 1
            y = trailing((t[col][:n] == value).astype(float), window)
            ax.plot(x, y, lw=0.8, color="k")
            for b, e, aff in peaks.get(peak_key, []) if peak_key else []:
                if b < n:
                    colour = "tab:green" if aff == "1" else ("tab:orange" if aff == "0" else "tab:blue")
                    ax.axvspan(b, min(e, n), color=colour, alpha=0.25, lw=0)
            ax.set_ylim(0, 1)
            ax.set_ylabel(label, rotation=0, ha="right", fontsize=8)
            ax.tick_params(labelsize=7)
        axes[i - 1].set_title("")
    axes[0].set_title("Fig. 8: a playground run (shaded: detected peaks; bite/bash peaks green if "
                      "affordant, orange if not)", fontsize=9)
    axes[-1].set_xlabel("time steps")
    save(fig, out_dir, "fig8_playground")


POLICY_STYLES = {"IAC": ("-", "tab:red"), "Q_LEARNING": ("--", "tab:purple"),
                 "RANDOM": (":", "tab:gray")}


def door(door_dir, out_dir):
    path = os.path.join(door_dir, "curves.csv")
    if not os.path.exists(path):
        usage_error(f"{door_dir}: no curves.csv (written by iac-experiment door)")
    curves = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            key = (row["setting"], row["measure"], row["policy"])
            curves.setdefault(key, []).append((int(row["step"]), float(row["value"])))
    settings = list(dict.fromkeys(k[0] for k in curves))
    fig, axes = plt.subplots(2, len(settings), figsize=(4.2 * len(settings), 6), squeeze=False)
    for col, setting in enumerate(settings):
        for row, (measure, ylabel) in enumerate((("mse", "open-room test MSE (mean)"),
                                                 ("open_room", "share of steps: room, door open"))):
            ax = axes[row][col]
            for (s, m, policy), pts in curves.items():
                if s != setting or m != measure:
                    continue
                style, colour = POLICY_STYLES.get(policy, ("-", None))
                x, y = zip(*pts)
                if measure == "open_room":
                    x = [v + 500 for v in x]  # the middle of each 1000-step window
                ax.plot(x, y, style, color=colour, label=policy, marker="o" if measure == "open_room" else None)
            ax.set_title(setting, fontsize=9)
            if row == 1:
                ax.set_xlabel("time steps")
            if col == 0:
                ax.set_ylabel(ylabel)
            if measure == "open_room":
                ax.axhline(0.05, color="black", lw=0.5)  # a uniform random explorer
            ax.legend(fontsize=7)
    fig.suptitle("Door room: IAC, Q-learning over learning progress and RANDOM")
    fig.tight_layout()
    save(fig, out_dir, "door")


def from_recording(path, out=None):
    """A recording's runner layout, exported by iac-tool into OUT/<name>-runner-layout when --out is
    given (nothing is written outside it), else next to the recording; a folder is returned as it
    is."""
    if not path.endswith(".mcap"):
        return path
    if not os.path.isfile(path):
        usage_error(f"{path}: no such recording")
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    tool = shutil.which("iac-tool") or os.path.join(root, "build", "services", "iac-tool")
    if not os.path.exists(tool):
        failure("drawing from a recording needs iac-tool (build it, or put it on PATH)")
    layout = path[: -len(".mcap")] + "-runner-layout"
    if out is not None:
        layout = os.path.join(out, os.path.basename(layout))
    r = subprocess.run([tool, "export", path, "--runner-layout", layout], stdout=subprocess.DEVNULL)
    if r.returncode != 0:
        failure(f"iac-tool export {path} failed (exit {r.returncode})")
    return layout


def main():
    ap = argparse.ArgumentParser(prog="figures.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("figure", choices=["fig4", "fig5", "fig6", "fig8", "door", "all"])
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--out")
    ap.add_argument("--until", type=int)
    a = ap.parse_args()
    if MISSING is not None:
        failure(f"{MISSING}: install python3-matplotlib and python3-numpy (Debian) "
                "and run with /usr/bin/python3")
    a.inputs = [(i.split("=", 1)[0] + "=" if "=" in i else "") + from_recording(i.split("=", 1)[-1], a.out)
                for i in a.inputs]
    first = a.inputs[0].split("=", 1)[-1]
    out = a.out or os.path.join(first if os.path.isdir(first) else os.path.dirname(first), "figures")
    if a.figure == "fig4":
        fig4(a.inputs[0], out, a.until)
    elif a.figure == "fig5":
        fig5(a.inputs[0], out, a.until)
    elif a.figure == "fig6":
        fig6(a.inputs, out)
    elif a.figure == "fig8":
        fig8(a.inputs[0], out, a.until)
    elif a.figure == "door":
        door(a.inputs[0], out)
    else:
        d = a.inputs[0]
        if os.path.exists(os.path.join(d, "curves.csv")):
            door(d, out)
        elif os.path.isdir(os.path.join(d, "typical_IAC")):
            fig4(os.path.join(d, "typical_IAC"), out, a.until or 5000)
            fig5(os.path.join(d, "typical_IAC"), out, a.until or 5000)
            fig6([os.path.join(d, "generalisation.csv")], out)
        elif os.path.isdir(os.path.join(d, "typical")):
            fig8(os.path.join(d, "typical"), out, a.until)
        else:
            t = read_trace(d)
            if "zone" in t:
                fig4(d, out, a.until)
                fig5(d, out, a.until)
                if os.path.exists(os.path.join(d, "generalisation.csv")):
                    fig6([f"run={d}"], out)
            else:
                fig8(d, out, a.until)


if __name__ == "__main__":
    main()
