#!/usr/bin/env python3
"""The patagium on members of the phantom family: for each seed, the member in both poses
(`ivorybill phantom --preset sample --vary SEED --pose tucked|spread`), its patagium modelled from the tucked
member's true rig, loaded with the spread member's true joint centres, solved, and compared with the spread scan's
fold (the patagium and patagium_fem stages). Per wing: the fold's thickness, the mesh and its quality, the solve's
time, the solved and the rigidly carried membrane's mean distance to the spread fold, the chord's lengthening in
points of the rig's chord, the largest principal stretch. Writes family_patagium.json into --out and prints a table.

  tests/bench/patagium_family_eval.py --ivorybill build/bin/ivorybill --seeds 3,7,11 --out runs/patagium_family
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

WING_JOINTS = ("_shoulder", "_elbow", "_wrist", "_major_digit")


def markups_of(rig_file, out):
    """The rig's wing joint centres as 3D Slicer markups (the second pose the patagium stage reads)."""
    rig = json.loads(Path(rig_file).read_text())
    points = [{"id": str(i + 1), "label": j["name"], "position": j["centre"]}
              for i, j in enumerate(j for j in rig["joints"] if j["name"].endswith(WING_JOINTS))]
    doc = {"@schema": "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/"
                      "Schema/markups-schema-v1.0.3.json#",
           "markups": [{"type": "Fiducial", "coordinateSystem": "LPS", "coordinateUnits": "mm",
                        "controlPoints": points}]}
    Path(out).write_text(json.dumps(doc, indent=1))


def run_member(ivorybill, seed, out):
    d = Path(out) / f"member_{seed}"
    for pose in ("tucked", "spread"):
        subprocess.run([ivorybill, "phantom", "--preset", "sample", "--vary", str(seed), "--pose", pose,
                        "--out", str(d / pose)], check=True, stdout=subprocess.DEVNULL,
                        stderr=subprocess.DEVNULL)
    markups_of(d / "spread" / "truth_rig.json", d / "spread_joints.mrk.json")
    (d / "patagium.yaml").write_text(
        f"pipeline: patagium_family\ninput: {d / 'tucked' / 'ct.nrrd'}\nstages:\n  load: {{}}\n  thresholds: {{}}\n"
        f"  skin_mask: {{}}\n  bone_mask: {{}}\n  patagium:\n    rig_file: {d / 'tucked' / 'truth_rig.json'}\n"
        f"    second_pose_joints: {d / 'spread_joints.mrk.json'}\n    second_pose_scan: {d / 'spread' / 'ct.nrrd'}\n"
        f"  patagium_fem: {{}}\n")
    run = subprocess.run([ivorybill, "run", str(d / "patagium.yaml"), "--out", str(d / "run"), "--force"],
                         capture_output=True, text=True)
    if run.returncode != 0:
        return {"seed": seed, "error": run.stderr.strip().splitlines()[-1] if run.stderr.strip() else "failed"}
    m = json.loads((d / "run" / "metrics.json").read_text())
    wings = {}
    for side in ("l", "r"):
        p, f = m["patagium"].get(side, {}), m["patagium_fem"].get(side, {})
        if "error" in p or not f:
            wings[side] = {"error": p.get("error", "not solved")}
            continue
        fold = f.get("to_second_scan_fold", {})
        wings[side] = {"thickness_mm": p["thickness_mm"], "tetrahedra": p["mesh"]["tetrahedra"],
                       "worst_radius_edge": p["mesh"]["worst_radius_edge"],
                       "above_radius_edge_bound": p["mesh"]["above_radius_edge_bound"],
                       "worst_min_dihedral_deg": p["mesh"]["worst_min_dihedral_deg"],
                       "solve_seconds": f["seconds"],
                       "solved_mean_mm": fold.get("solved", {}).get("mean_mm"),
                       "rigid_mean_mm": fold.get("rigidly_carried", {}).get("mean_mm"),
                       "chord_lengthening_points_of_rig": f["chord_lengthening_points_of_rig"],
                       "max_principal_stretch": f["max_principal_stretch"]}
    return {"seed": seed, "wings": wings}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ivorybill", default="build/bin/ivorybill")
    ap.add_argument("--seeds", default="3,7,11", help="comma-separated seeds of the family (>= 1)")
    ap.add_argument("--out", default="runs/patagium_family")
    a = ap.parse_args()
    Path(a.out).mkdir(parents=True, exist_ok=True)
    results = [run_member(a.ivorybill, int(s), a.out) for s in a.seeds.split(",")]
    (Path(a.out) / "family_patagium.json").write_text(json.dumps(results, indent=1))
    print("| seed | wing | thickness mm | tets | worst r-e (> 2) | solve s | solved / rigid mm | chord points | stretch |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in results:
        if "error" in r:
            print(f"| {r['seed']} | - | {r['error']} |||||||")
            continue
        for side, w in r["wings"].items():
            if "error" in w:
                print(f"| {r['seed']} | {side} | {w['error']} |||||||")
                continue
            print(f"| {r['seed']} | {side} | {w['thickness_mm']:.2f} | {w['tetrahedra']} | "
                  f"{w['worst_radius_edge']:.1f} ({w['above_radius_edge_bound']}) | {w['solve_seconds']:.0f} | "
                  f"{w['solved_mean_mm']:.2f} / {w['rigid_mean_mm']:.2f} | {w['chord_lengthening_points_of_rig']:.1f} | "
                  f"{w['max_principal_stretch']:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
