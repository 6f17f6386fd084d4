#!/usr/bin/python3
"""deploy/bench-report on a hand-made bench-all folder: each figure's
median, range, baseline and ratio worked out by hand from the outputs'
per-repetition values; a missing output exits 1 naming the file."""

import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REPORT = os.path.join(ROOT, "deploy", "bench-report")


def write(d, name, text):
    with open(os.path.join(d, name), "w") as fh:
        fh.write(text)


def gbench_run(name, **values):
    return dict(run_name=name, name=name, run_type="iteration", **values)


def make_folder(d):
    ran = ["bench-stack.txt", "bench-recorder.json", "bench-shards.txt", "bench-failover.txt",
           "bench-soak.json"]
    write(d, "run.json", json.dumps({"date": "2026-12-17T04:00:00Z", "commit": "abc1234",
                                     "build": "Release", "command": "deploy/bench-all",
                                     "load_before": "1.00 1.00 1.00",
                                     "load_after": "2.00 2.00 2.00", "ran": ran}))
    runs = [gbench_run("BM_ToyRoomRun/steps:5000", items_per_second=v) for v in (250e3, 240e3, 260e3)]
    runs += [gbench_run("BM_ToyRoomRun/steps:50000", items_per_second=v) for v in (160e3, 150e3, 170e3)]
    runs.append(dict(runs[0], run_type="aggregate", aggregate_name="median"))  # ignored
    write(d, "gbench.json", json.dumps({"benchmarks": runs}))
    write(d, "bench-stack.txt", "".join(
        f"  repetition {i}: ddsperf {rt} round trips/s, lockstep {lock} steps/s, free-running "
        f"{free} steps/s (5000 of 5000 transitions learnt; progress age mean 1, max 2 steps)\n"
        for i, (rt, lock, free) in enumerate([(20000, 6000, 11000), (30000, 7000, 12000),
                                               (24000, 5000, 13000)], 1)))
    write(d, "bench-recorder.json", json.dumps({
        "bench": "bench-recorder", "seconds": 4, "stack_steps": 20000, "load_before": 1,
        "load_after": 2, "recorder_missed": 0, "stack_missed_reliable": 0, "stack_runs_short": 0,
        "repetitions": {"ddsperf_sub_samples_per_s": [200e3, 400e3, 300e3],
                        "recorder_samples_per_s": [450e3, 420e3, 500e3],
                        "recorder_mib_per_s": [5, 6, 7],
                        "ddsperf_sub_cpu_us_per_sample": [0.5, 0.7, 0.6],
                        "recorder_cpu_us_per_sample": [1.2, 1.5, 1.8],
                        "stack_with_recorder_steps_per_s": [9000, 8000, 10000]}}))
    write(d, "bench-shards.txt", "  repetition 1: 1 predictor 4000 transitions/s; 2 predictors "
          "5000 transitions/s, exemplars kept per instance: 1 2\n  repetition 2: 1 predictor 3000 "
          "transitions/s; 2 predictors 6000 transitions/s, exemplars kept per instance: 1 2\n")
    write(d, "bench-failover.txt", "  run 1: predictor-1 killed; next transition 600 us later (a "
          "step takes 300 us)\n  run 2: predictor-2 killed; next transition 400 us later (a step "
          "takes 200 us)\n  run 3: predictor-3 killed; next transition 500 us later (a step takes "
          "250 us)\n")
    write(d, "bench-soak.json", json.dumps({
        "checkpoints": [{"step": 100000, "peak_kib": {"predictor": 40000},
                         "budget_kib": {"predictor": 50000}},
                        {"step": 200000, "peak_kib": {"predictor": 45000},
                         "budget_kib": {"predictor": 44000}}],
        "pass": {"predictor": False}}))


def expect(failures, what, got, want):
    if isinstance(want, float) and got is not None and abs(got - want) < 1e-9 * max(1, abs(want)):
        return
    if got != want:
        failures.append(f"{what}: got {got!r}, want {want!r}")


def check(d):
    failures = []
    r = subprocess.run([REPORT, d], capture_output=True, text=True)
    if r.returncode != 0:
        return [f"bench-report exited {r.returncode}: {r.stderr}"]
    j = json.load(open(os.path.join(d, "bench-all.json")))
    expect(failures, "schema", j["schema"], "iac.bench-all/1")
    expect(failures, "load_after", j["load_after"], "2.00 2.00 2.00")
    f = {x["name"]: x for x in j["figures"]}
    toy = f["toy-room run in one process, 50000 steps"]
    expect(failures, "toy 50k median", toy["value"]["median"], 160e3)
    expect(failures, "toy 50k range", (toy["value"]["min"], toy["value"]["max"]), (150e3, 170e3))
    expect(failures, "toy 50k ratio to 5k", toy["ratio"], 160e3 / 250e3)
    expect(failures, "toy 50k goal met", toy["met"], False)
    lock = f["lockstep over DDS, 5000 steps"]
    expect(failures, "lockstep baseline (round trips / 2)", lock["baseline"]["median"], 12000.0)
    expect(failures, "lockstep ratio", lock["ratio"], 6000 / 12000)
    expect(failures, "free-running median", f["free-running over DDS, 5000 steps"]["value"]["median"],
           12000.0)
    rec = f["recorder, ddsperf's 200 B stream"]
    expect(failures, "recorder ratio", rec["ratio"], 450e3 / 300e3)
    expect(failures, "recorder goal met", rec["met"], True)
    cpu = f["recorder's CPU time a sample of that stream"]
    expect(failures, "recorder CPU ratio", cpu["ratio"], 1.5 / 0.6)
    shards = f["2 predictor shards, transitions learnt"]
    expect(failures, "shards ratio", shards["ratio"], 5500 / 3500)
    fo = f["fail-over: kill to the next transition"]
    expect(failures, "fail-over ratio", fo["ratio"], 500 / 250)
    soak = f["predictor peak resident memory at 200000 steps"]
    expect(failures, "soak ratio and verdict", (soak["ratio"], soak["met"]), (45000 / 44000, False))
    if "| lockstep over DDS, 5000 steps | steps/s | 6,000 (5,000 to 7,000) |" not in r.stdout:
        failures.append("the printed table lacks the lockstep row:\n" + r.stdout)
    if not os.path.getsize(os.path.join(d, "performance.png")):
        failures.append("performance.png is empty")
    # A bench that ran but left no output: exit 1, naming the file.
    os.remove(os.path.join(d, "bench-shards.txt"))
    r = subprocess.run([REPORT, d], capture_output=True, text=True)
    expect(failures, "exit status without bench-shards.txt", r.returncode, 1)
    if "bench-shards.txt" not in r.stderr:
        failures.append(f"the error does not name bench-shards.txt: {r.stderr}")
    return failures


def main():
    with tempfile.TemporaryDirectory() as d:
        make_folder(d)
        failures = check(d)
    for x in failures:
        print("FAIL", x)
    print("ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
