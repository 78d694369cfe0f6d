#!/usr/bin/env python3
"""Reconstruct benchmark: ivorybill against the stock VTK pipeline and scikit-image, same volumes, one run.

    python3 tests/bench/run_reconstruct_bench.py [--sizes sample medium thesis] [--repeats 3]

For each size it makes the phantom (raw NRRD, cached in build/bench/data), then alternates, `repeats`
times: the stock VTK chain (tests/bench/stock_vtk_reconstruct.cpp), ivorybill's reconstruct pipeline
decimated to the stock chain's triangle counts, and scikit-image's marching_cubes for the isosurface step
alone. It prints medians and ratios (the machine is shared and noisy) and writes
build/bench/reconstruct_bench.json and .md.
"""
import argparse
import os
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"
BENCH = BUILD / "bench"
IVORYBILL = BUILD / "bin" / "ivorybill"
STOCK = BENCH / "stock_vtk_reconstruct"


def run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True, **kw)


def phantom(size):
    out = BENCH / "data" / size
    if not (out / "truth.json").exists():
        print(f"making the {size} phantom ...", flush=True)
        run([IVORYBILL, "phantom", "--preset", size, "--raw", "--out", out])
    return out / "ct.nrrd"


def ivorybill_run(ct, run_dir, sets):
    cmd = [IVORYBILL, "run", ROOT / "pipelines" / "reconstruct.yaml", "--input", ct, "--out", run_dir, "--force",
           "--set", "qa_images.enabled=false", "--set", "surface_metrics.compare_with_truth=false"]
    for s in sets:
        cmd += ["--set", s]
    t = time.perf_counter()
    run(cmd)
    wall = time.perf_counter() - t
    manifest = json.loads((run_dir / "manifest.json").read_text())
    metrics = json.loads((run_dir / "metrics.json").read_text())
    return wall, manifest, metrics


def median(xs):
    return statistics.median(xs)


def bench_size(size, repeats):
    ct = phantom(size)
    work = BENCH / "work" / size
    work.mkdir(parents=True, exist_ok=True)
    # A first ivorybill run picks the thresholds from the histogram; both pipelines then use them.
    _, _, m0 = ivorybill_run(ct, work / "ivorybill", [])  # thresholds only; truth metrics are off in the timed runs
    skin_hu = m0["thresholds"]["air_tissue_hu"]
    bone_hu = m0["thresholds"]["tissue_bone_hu"]
    rows = {"stock_wall": [], "stock_rss": [], "stock_hp_wall": [], "ivb_wall": [], "ivb_rss": [], "ivb_iso": [],
            "sk_iso": []}
    stock = None
    for r in range(repeats):
        stock = json.loads(run([STOCK, ct, skin_hu, bone_hu, work]).stdout)
        rows["stock_wall"].append(stock["wall_s"])
        rows["stock_rss"].append(stock["peak_rss_bytes"])
        # The stock chain again with the huge-page malloc tunable ivorybill sets for itself (src/cli/main.cpp),
        # to show how much of the difference that alone makes.
        hp = json.loads(run([STOCK, ct, skin_hu, bone_hu, work],
                            env={**os.environ, "GLIBC_TUNABLES": "glibc.malloc.hugetlb=1"}).stdout)
        rows["stock_hp_wall"].append(hp["wall_s"])
        sets = [f"thresholds.air_tissue_hu={skin_hu}", f"thresholds.tissue_bone_hu={bone_hu}",
                f"skin_surface.target_triangles={stock['skin']['triangles']}",
                f"skeleton_surface.target_triangles={stock['skeleton']['triangles']}"]
        wall, manifest, metrics = ivorybill_run(ct, work / "ivorybill", sets)
        rows["ivb_wall"].append(wall)
        rows["ivb_rss"].append(manifest["memory"]["peak_rss_bytes"])
        rows["ivb_iso"].append(metrics["skin_surface"]["isosurface"]["seconds"] +
                               metrics["skeleton_surface"]["isosurface"]["seconds"])
        # Debian's python3-skimage belongs to the system interpreter, whatever python runs this script.
        sk = json.loads(run(["/usr/bin/python3", Path(__file__).parent / "skimage_marching_cubes.py", ct, skin_hu, bone_hu]).stdout)
        rows["sk_iso"].append(sk[str(skin_hu)]["seconds"] + sk[str(bone_hu)]["seconds"])
        print(f"  {size} repeat {r + 1}: stock {stock['wall_s']:.2f} s, ivorybill {wall:.2f} s, "
              f"isosurface {rows['ivb_iso'][-1]:.2f} s vs scikit-image {rows['sk_iso'][-1]:.2f} s", flush=True)
    voxels = sk["voxels"]
    med = {k: median(v) for k, v in rows.items()}
    return {
        "size": size, "voxels": voxels, "repeats": repeats, "thresholds_hu": [skin_hu, bone_hu],
        "triangles": {"skin": stock["skin"]["triangles"], "skeleton": stock["skeleton"]["triangles"]},
        "stock_steps_s": {k: stock["skin"][k] + stock["skeleton"][k] for k in
                          ("flying_edges_s", "connectivity_s", "windowed_sinc_s", "quadric_decimation_s", "write_s")},
        "median": med,
        "speedup_whole": med["stock_wall"] / med["ivb_wall"],
        "speedup_vs_stock_with_huge_pages": med["stock_hp_wall"] / med["ivb_wall"],
        "rss_ratio": med["ivb_rss"] / med["stock_rss"],
        "speedup_isosurface_vs_skimage": med["sk_iso"] / med["ivb_iso"],
        "raw": rows,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", nargs="+", default=["sample", "medium", "thesis"])
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    run([ROOT / "scripts" / "install_deps.sh", "--bench"])
    run([ROOT / "scripts" / "build.sh"])
    results = [bench_size(s, a.repeats) for s in a.sizes]
    lines = ["| size | voxels | stock VTK s | ivorybill s | speed-up | stock+huge pages s | speed-up | RSS stock | "
             "RSS ivorybill | RSS ratio | isosurface s | scikit-image s | iso speed-up | ivorybill ns/voxel |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        m = r["median"]
        lines.append(f"| {r['size']} | {r['voxels']:,} | {m['stock_wall']:.2f} | {m['ivb_wall']:.2f} | "
                     f"{r['speedup_whole']:.2f}x | {m['stock_hp_wall']:.2f} | {r['speedup_vs_stock_with_huge_pages']:.2f}x | "
                     f"{m['stock_rss'] / 1e9:.2f} GB | {m['ivb_rss'] / 1e9:.2f} GB | "
                     f"{r['rss_ratio']:.2f} | {m['ivb_iso']:.2f} | {m['sk_iso']:.2f} | "
                     f"{r['speedup_isosurface_vs_skimage']:.2f}x | {1e9 * m['ivb_wall'] / r['voxels']:.1f} |")
    table = "\n".join(lines)
    print("\nmedians of", a.repeats, "runs\n" + table)
    (BENCH / "reconstruct_bench.json").write_text(json.dumps(results, indent=2))
    (BENCH / "reconstruct_bench.md").write_text(table + "\n")


if __name__ == "__main__":
    main()
