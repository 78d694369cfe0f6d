#!/usr/bin/env python3
"""Runs a pipeline over members of the phantom family and measures it against each variant's truth.

For each seed: `ivorybill phantom --vary SEED --voxel-mm V` (V drawn per seed within --voxel-range), then
`ivorybill run PIPELINE` on it, then the numbers a user would check, from metrics.json:
  - wing joints (shoulder, elbow, wrist per side): found (identifiable), error in voxels, within 1.5 voxels;
  - bone names against the true bone labels: right, wrong (a bone named as another);
  - the symmetry plane's angle to the true midsagittal plane, with the variant's asymmetry;
  - the skeleton's enclosed volume and surface distance against the truth;
  - the stage that failed, if one did.
Writes family.json and family.md (a table per variant and the totals against the targets) into --out.

  tests/bench/phantom_family_eval.py --ivorybill build/bin/ivorybill --seeds 1-20 --out runs/family
"""
import argparse
import json
import random
import subprocess
import sys
import time
from pathlib import Path

WING_JOINTS = [f"{s}_{j}" for s in ("l", "r") for j in ("shoulder", "elbow", "wrist")]


def seeds_from(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            lo, hi = part.split("-")
            out.extend(range(int(lo), int(hi) + 1))
        else:
            out.append(int(part))
    return out


def run(cmd, log):
    with open(log, "w") as f:
        return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode


def failed_stage(log):
    """The run's last error line (`ivorybill: <stage>: <message>`)."""
    lines = [l for l in log.read_text().splitlines() if l.startswith("ivorybill:")]
    return lines[-1][len("ivorybill:"):].strip() if lines else "failed"


def evaluate(args, seed):
    rng = random.Random(seed)
    voxel = round(rng.uniform(*args.voxel_range), 3)
    variant = args.out / f"v{seed}"
    run_dir = args.out / f"run{seed}"
    row = {"seed": seed, "voxel_mm": voxel}
    t0 = time.time()
    if not (variant / "truth.json").exists():
        cmd = [args.ivorybill, "phantom", "--preset", "sample", "--pose", args.pose, "--vary", str(seed),
               "--voxel-mm", str(voxel), "--out", str(variant)]
        if args.feathers:
            cmd.append("--feathers")
        if run(cmd, args.out / f"v{seed}.log") != 0:
            row["failed"] = "phantom"
            return row
    truth = json.loads((variant / "truth.json").read_text())
    v = truth["variation"]
    row["variation"] = {k: v[k] for k in ("interior", "joint_space_mm", "fused_forearm", "size_scale")}
    row["variation"]["wing_poses"] = [v["left_wing"]["pose"] or args.pose, v["right_wing"]["pose"] or args.pose]
    row["dims"] = truth["scan"]["dims"]
    row["phantom_seconds"] = round(time.time() - t0, 1)
    t1 = time.time()
    cmd = [args.ivorybill, "run", args.pipeline, "--input", str(variant / "ct.nrrd"), "--out", str(run_dir), "--force"]
    if args.cache:
        cmd += ["--cache", str(args.cache)]
    for s in args.set or []:
        cmd += ["--set", s]
    code = run(cmd, args.out / f"run{seed}.log")
    row["run_seconds"] = round(time.time() - t1, 1)
    metrics_file = run_dir / "metrics.json"
    metrics = json.loads(metrics_file.read_text()) if metrics_file.exists() else {}
    if code != 0:
        row["failed"] = failed_stage(args.out / f"run{seed}.log")
    rig = metrics.get("rig", {})
    rig_truth = rig.get("truth") or {}
    joints = rig_truth.get("joints", {})
    row["joints"] = {}
    for name in WING_JOINTS:
        j = joints.get(name, {})
        row["joints"][name] = j.get("error_voxels")
    naming = rig_truth.get("naming") or {}
    row["names_right"] = naming.get("right")
    row["names_wrong"] = naming.get("wrong", [])
    sym = (metrics.get("symmetry") or {}).get("truth") or {}
    row["symmetry_angle_deg"] = sym.get("angle_deg")
    sk = ((metrics.get("surface_metrics") or {}).get("truth") or {}).get("skeleton") or {}
    row["skeleton_volume_error_percent"] = sk.get("volume_error_percent")
    row["skeleton_p95_voxels"] = (sk.get("distance") or {}).get("p95_voxels")
    return row


def fmt(x, spec=".2f"):
    return "—" if x is None else format(x, spec)


def summarise(rows, tolerance_voxels):
    sides = found = within = wrong = 0
    for r in rows:
        for name in WING_JOINTS:
            sides += 1
            e = r.get("joints", {}).get(name)
            if e is not None:
                found += 1
                within += e <= tolerance_voxels
        wrong += len(r.get("names_wrong") or [])
    angles = [r["symmetry_angle_deg"] for r in rows if r.get("symmetry_angle_deg") is not None]
    asym = [r["symmetry_angle_deg"] for r in rows
            if r.get("symmetry_angle_deg") is not None and len(set(r["variation"]["wing_poses"])) > 1]
    return {
        "variants": len(rows),
        "failed_runs": sum(1 for r in rows if "failed" in r),
        "wing_joints": sides,
        "found_percent": 100.0 * found / sides if sides else None,
        "within_1_5_voxels_percent": 100.0 * within / sides if sides else None,
        "wrong_names": wrong,
        "symmetry_max_angle_deg": max(angles) if angles else None,
        "symmetry_max_angle_asymmetric_deg": max(asym) if asym else None,
    }


def markdown(rows, summary):
    lines = ["| seed | voxel mm | interior | joint space | forearm | wings | " + " | ".join(WING_JOINTS) +
             " | wrong names | symmetry ° | skeleton vol % | skeleton p95 vox | failed |",
             "|" + "---|" * (12 + len(WING_JOINTS))]
    for r in rows:
        v = r.get("variation", {})
        js = v.get("joint_space_mm")
        lines.append("| " + " | ".join([
            str(r["seed"]), fmt(r["voxel_mm"], ".3f"), v.get("interior", "—"),
            "—" if js is None else f"{js:.2f}", "one piece" if v.get("fused_forearm") else "two",
            "/".join(v.get("wing_poses", [])),
            *[fmt(r.get("joints", {}).get(n)) for n in WING_JOINTS],
            ", ".join(f"{w['name']}→{w['truth']}" for w in r.get("names_wrong") or []) or "0",
            fmt(r.get("symmetry_angle_deg")), fmt(r.get("skeleton_volume_error_percent"), ".1f"),
            fmt(r.get("skeleton_p95_voxels")), r.get("failed", "")]) + " |")
    lines.append("")
    lines.append("Totals: " + ", ".join(f"{k} {fmt(v) if isinstance(v, float) else v}" for k, v in summary.items()))
    return "\n".join(lines) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--ivorybill", default="build/bin/ivorybill")
    p.add_argument("--pipeline", default="pipelines/rig.yaml")
    p.add_argument("--seeds", default="1-20")
    p.add_argument("--pose", default="tucked", choices=["tucked", "spread"])
    p.add_argument("--feathers", action="store_true")
    p.add_argument("--voxel-range", type=float, nargs=2, default=[0.6, 1.2], metavar=("LO", "HI"))
    p.add_argument("--tolerance-voxels", type=float, default=1.5)
    p.add_argument("--out", type=Path, default=Path("runs/family"))
    p.add_argument("--cache", type=Path, help="stage cache: reruns recompute only the stages whose options changed")
    p.add_argument("--set", action="append", help="stage.key=value passed to ivorybill run (repeatable)")
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for seed in seeds_from(args.seeds):
        row = evaluate(args, seed)
        rows.append(row)
        print(json.dumps(row), flush=True)
    summary = summarise(rows, args.tolerance_voxels)
    (args.out / "family.json").write_text(json.dumps({"rows": rows, "summary": summary}, indent=2) + "\n")
    (args.out / "family.md").write_text(markdown(rows, summary))
    print(markdown(rows, summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
