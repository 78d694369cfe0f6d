#!/usr/bin/env python3
"""Sweep benchmark: `ivorybill sweep --jobs 2` against the same runs as separate `ivorybill run` calls.

    python3 tests/bench/run_sweep_bench.py [--sweep configs/sweep_thresholds.yaml] [--repeats 3] [--jobs 2]
                                           [--set stage.key=value ...]

It expands the sweep once (`--dry-run` is not needed: the sweep folder's sweep.json lists every run's
parameters), then alternates, `repeats` times: the whole sweep into a fresh folder (its own empty stage cache),
and the same runs one after the other with `ivorybill run` (what a shell loop does). `--set` adds fixed options
to both sides (e.g. qa_images.enabled=false). It checks that the two give the same metrics for every run,
and prints medians, the ratio and where the sweep's time went (stage seconds summed over runs, computed vs
reused from the cache). Writes build/bench/sweep_bench.json.
"""
import argparse
import csv
import json
import shutil
import statistics
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "build" / "bench"
IVORYBILL = BENCH / "ivorybill"  # a copy of build/bin/ivorybill: a rebuild during the benchmark changes nothing


def sweep_file_with(base, sets, scan):
    """A copy of the sweep file with extra fixed options (and another input), beside the original so relative
    paths hold."""
    if not sets and not scan:
        return base
    text = base.read_text()
    if scan:
        text += f"\ninputs: [{scan}]\n"
    lines = "".join(f"  {s.split('=', 1)[0]}: {s.split('=', 1)[1]}\n" for s in sets)
    if "\nset:\n" in text:
        text = text.replace("\nset:\n", "\nset:\n" + lines, 1)
    else:
        text += "\nset:\n" + lines
    copy = base.parent / f".bench_{base.name}"
    copy.write_text(text)
    return copy


def timed(cmd):
    t = time.perf_counter()
    subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True)
    return time.perf_counter() - t


def metrics_of(run_dir):
    m = json.loads((run_dir / "metrics.json").read_text())
    flat = {}

    def walk(j, prefix):
        for k, v in j.items():
            key = f"{prefix}{k}"
            if isinstance(v, dict):
                walk(v, key + ".")
            elif isinstance(v, (int, float)) and not isinstance(v, bool) and "seconds" not in key:
                flat[key] = v
    walk(m, "")
    return flat


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sweep", default=str(ROOT / "configs" / "sweep_thresholds.yaml"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--preset", default="", help="run the sweep on this phantom preset (made on demand) instead")
    a = ap.parse_args()
    work = BENCH / "sweep"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    shutil.copy2(ROOT / "build" / "bin" / "ivorybill", IVORYBILL)
    scan = ""
    if a.preset:
        data = BENCH / "data" / a.preset
        if not (data / "truth.json").exists():
            subprocess.run([str(IVORYBILL), "phantom", "--preset", a.preset, "--raw", "--out", str(data)], check=True)
        scan = str(data / "ct.nrrd")
    sweep = sweep_file_with(Path(a.sweep).resolve(), a.set, scan)
    spec = None
    sweep_s, separate_s = [], []
    for rep in range(a.repeats):
        out = work / f"sweep{rep}"
        sweep_s.append(timed([IVORYBILL, "sweep", sweep, "--out", out, "--jobs", a.jobs]))
        spec = json.loads((out / "sweep.json").read_text())
        pipeline = spec["pipeline"]["file"]
        fixed = spec.get("set", [])
        t = 0.0
        for run in spec["runs"]:
            cmd = [IVORYBILL, "run", pipeline, "--input", run["input"], "--out", work / f"separate{rep}" / run["id"]]
            for s in fixed:
                cmd += ["--set", s]
            for path, value in run["parameters"].items():
                cmd += ["--set", f"{path}={value}"]
            t += timed(cmd)
        separate_s.append(t)
        print(f"repeat {rep + 1}: sweep {sweep_s[-1]:.2f} s, separate runs {separate_s[-1]:.2f} s", flush=True)

    # Same results both ways.
    differing = []
    for run in spec["runs"]:
        a_m = metrics_of(work / "sweep0" / "runs" / run["id"])
        b_m = metrics_of(work / "separate0" / run["id"])
        for k in a_m.keys() | b_m.keys():
            x, y = a_m.get(k), b_m.get(k)
            if x is None or y is None or abs(x - y) > 1e-9 * max(1.0, abs(x), abs(y)):
                differing.append((run["id"], k, x, y))

    # Where the sweep's time went.
    computed, reused = {}, {}
    for run in spec["runs"]:
        m = json.loads((work / "sweep0" / "runs" / run["id"] / "manifest.json").read_text())
        for s in m["stages"]:
            bucket = reused if s.get("cache") == "hit" else computed
            bucket[s["name"]] = bucket.get(s["name"], 0.0) + s["seconds"]
    sep_stage = {}
    for run in spec["runs"]:
        m = json.loads((work / "separate0" / run["id"] / "manifest.json").read_text())
        for s in m["stages"]:
            sep_stage[s["name"]] = sep_stage.get(s["name"], 0.0) + s["seconds"]

    result = {
        "runs": len(spec["runs"]), "jobs": a.jobs, "extra_sets": a.set, "preset": a.preset,
        "sweep_seconds": sweep_s, "separate_seconds": separate_s,
        "sweep_median_s": statistics.median(sweep_s), "separate_median_s": statistics.median(separate_s),
        "ratio": statistics.median(separate_s) / statistics.median(sweep_s),
        "metrics_differing": len(differing), "metrics_differing_examples": differing[:5],
        "sweep_stage_seconds_computed": computed, "sweep_stage_seconds_reused": reused,
        "separate_stage_seconds": sep_stage,
    }
    name = "sweep_bench" + (f"_{a.preset}" if a.preset else "") + ("_" + "_".join(x.split("=")[0] for x in a.set) if a.set else "")
    (BENCH / f"{name}.json").write_text(json.dumps(result, indent=2))
    print(f"\n{len(spec['runs'])} runs, --jobs {a.jobs}{' with ' + ' '.join(a.set) if a.set else ''}"
          f"{' on the ' + a.preset + ' phantom' if a.preset else ''}")
    print(f"sweep median {result['sweep_median_s']:.2f} s, separate runs median {result['separate_median_s']:.2f} s, "
          f"ratio {result['ratio']:.2f}x")
    print(f"metrics differing between the two: {len(differing)}")
    print("stage seconds summed over the runs (separate | sweep computed | sweep reused from cache):")
    for name in sep_stage:
        print(f"  {name:<18} {sep_stage[name]:7.2f} | {computed.get(name, 0):7.2f} | {reused.get(name, 0):7.2f}")
    if sweep != Path(a.sweep).resolve():
        sweep.unlink()


if __name__ == "__main__":
    main()
