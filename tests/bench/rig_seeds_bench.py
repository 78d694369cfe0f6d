#!/usr/bin/env python3
"""Rig robustness over noise seeds: the sample phantom drawn with other noise, both poses, through the rig pipeline.

    python3 tests/bench/rig_seeds_bench.py [--seeds 1 2 3 4 5] [--set stage.key=value ...]

For each seed it writes the tucked and the spread sample phantom (`ivorybill phantom --preset sample --seed N`) and
runs `ivorybill run pipelines/rig.yaml --input TUCKED --set rig.second_pose=SPREAD`. It then prints, per seed, the
number of named bones and each wing joint's combined error in voxels with its error/sd ("-" where the joint has no
centre), then how many of the joints placed by rules were placed, how many lie within 2 and 4 voxels of the truth,
and which have an error/sd above 3. Seed 1 is the bundled scan. Writes build/bench/rig_seeds_bench.json.
"""
import argparse
import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "build" / "bench"
IVORYBILL = ROOT / "build" / "bin" / "ivorybill"
JOINTS = ["l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist"]


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stdout}{r.stderr}")


def one_seed(seed, sets):
    folder = BENCH / "rig_seeds" / f"seed_{seed}"
    for pose in ("tucked", "spread"):
        if not (folder / pose / "truth.json").exists():
            run([IVORYBILL, "phantom", "--preset", "sample", "--pose", pose, "--seed", str(seed), "--out", folder / pose])
    out = folder / "run"
    cmd = [IVORYBILL, "run", ROOT / "pipelines" / "rig.yaml", "--input", folder / "tucked" / "ct.nrrd", "--set",
           f"rig.second_pose={folder / 'spread' / 'ct.nrrd'}", "--set", "qa_images.all_views=false", "--out", out,
           "--force"]
    for s in sets:
        cmd += ["--set", s]
    run(cmd)
    rig = json.loads((out / "metrics.json").read_text())["rig"]
    truth = rig.get("truth", {}).get("joints", {})
    joints = {}
    for j in JOINTS:
        c = truth.get(j, {}).get("combined")
        joints[j] = None if c is None else {"error_voxels": c["error_voxels"], "error_over_sd": c["error_over_sd"]}
    # The joints placed by rules (neck, tail, digits, legs, end sites): how many, and how far off.
    placed = json.loads((out / "joints.json").read_text())["joints"]
    rules = {}
    for name, j in placed.items():
        if j.get("kind") == "rule" and j["identifiable"] and name in truth:
            rules[name] = {"error_voxels": truth[name]["error_voxels"], "error_over_sd": truth[name]["error_over_sd"]}
    return {"seed": seed, "bones_named": rig["bones_named"], "seconds": rig["seconds"], "joints": joints,
            "rule_joints": rules, "rule_joints_total": sum(1 for j in placed.values() if j.get("kind") == "rule")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--set", action="append", default=[], help="stage.key=value for every run")
    args = ap.parse_args()
    if not IVORYBILL.exists():
        raise SystemExit(f"{IVORYBILL} not found: build first (scripts/build.sh)")
    rows = [one_seed(s, args.set) for s in args.seeds]
    print(f"{'seed':>4} {'named':>5} " + " ".join(f"{j:>14}" for j in JOINTS))
    for r in rows:
        cells = []
        for j in JOINTS:
            e = r["joints"][j]
            cells.append(f"{'-':>14}" if e is None else f"{e['error_voxels']:6.2f} ({e['error_over_sd']:4.1f})")
        print(f"{r['seed']:>4} {r['bones_named']:>5} " + " ".join(cells))
    print("cells: combined error in voxels (error/sd); target: within 1 voxel, error/sd 0.3-3")
    within = sum(1 for r in rows for j in JOINTS if r["joints"][j] and r["joints"][j]["error_voxels"] < 1.0)
    print(f"{within} of {len(rows) * len(JOINTS)} joints within 1 voxel")
    print("\njoints placed by rules (neck, head, tail, digits, legs, end sites):")
    print(f"{'seed':>4} {'placed':>8} {'<2 vox':>7} {'<4 vox':>7}  error/sd > 3")
    for r in rows:
        e = r["rule_joints"]
        near2 = sum(1 for v in e.values() if v["error_voxels"] < 2.0)
        near4 = sum(1 for v in e.values() if v["error_voxels"] < 4.0)
        over = [f"{n} {v['error_voxels']:.1f} vox ({v['error_over_sd']:.1f})" for n, v in sorted(e.items())
                if v["error_over_sd"] and v["error_over_sd"] > 3.0]
        print(f"{r['seed']:>4} {len(e):>3} of {r['rule_joints_total']:<2} {near2:>7} {near4:>7}  {', '.join(over) or '-'}")
    BENCH.mkdir(parents=True, exist_ok=True)
    (BENCH / "rig_seeds_bench.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
