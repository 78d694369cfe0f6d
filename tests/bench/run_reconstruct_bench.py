#!/usr/bin/env python3
"""Reconstruct benchmark: ivorybill against the stock VTK pipeline and scikit-image, same volumes, one run.

    python3 tests/bench/run_reconstruct_bench.py [--sizes sample medium thesis] [--formats raw gzip]
                                                 [--repeats 3] [--data DIR] [--nice N]

For each size and format it makes the phantom (`ivorybill phantom`, raw NRRD with --raw, gzip NRRD as 3D
Slicer saves a scan otherwise; cached in DIR, default build/bench/data), then alternates, `repeats` times:
the stock VTK chain (tests/bench/stock_vtk_reconstruct.cpp, vtkNrrdReader reads both encodings), the same
chain with the huge-page malloc tunable ivorybill sets for itself, ivorybill's reconstruct pipeline decimated
to the stock chain's triangle counts, and (raw only) scikit-image's marching_cubes for the isosurface step
alone. It prints medians and ratios side by side (the machine is shared and noisy), the peak memory of both,
the median seconds of every ivorybill stage and of every stock step, and writes
build/bench/reconstruct_bench.json and .md.
"""
import argparse
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"
BENCH = BUILD / "bench"
IVORYBILL = BUILD / "bin" / "ivorybill"
STOCK = BENCH / "stock_vtk_reconstruct"
STOCK_STEPS = ("flying_edges_s", "connectivity_s", "windowed_sinc_s", "quadric_decimation_s", "write_s")

NICE = []  # ["nice", "-n", N] when --nice is given


def run(cmd, **kw):
    return subprocess.run(NICE + [str(c) for c in cmd], check=True, capture_output=True, text=True, **kw)


def phantom(data, size, fmt):
    out = data / f"{size}-{fmt}"
    if not (out / "truth.json").exists():
        print(f"making the {size} phantom ({fmt}) ...", flush=True)
        run([IVORYBILL, "phantom", "--preset", size, "--out", out] + (["--raw"] if fmt == "raw" else []))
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


def bench_case(data, size, fmt, repeats, thresholds):
    ct = phantom(data, size, fmt)
    work = BENCH / "work" / f"{size}-{fmt}"
    work.mkdir(parents=True, exist_ok=True)
    if size not in thresholds:
        # A first ivorybill run picks the thresholds from the histogram; both pipelines then use them.
        _, _, m0 = ivorybill_run(ct, work / "ivorybill", [])
        thresholds[size] = (m0["thresholds"]["air_tissue_hu"], m0["thresholds"]["tissue_bone_hu"])
    skin_hu, bone_hu = thresholds[size]
    rows = {"stock_wall": [], "stock_read": [], "stock_rss": [], "stock_hp_wall": [], "ivb_wall": [],
            "ivb_rss": [], "ivb_iso": [], "sk_iso": []}
    stages, steps = {}, {k: [] for k in STOCK_STEPS}
    stock = sk = None
    for r in range(repeats):
        stock = json.loads(run([STOCK, ct, skin_hu, bone_hu, work]).stdout)
        rows["stock_wall"].append(stock["wall_s"])
        rows["stock_read"].append(stock["read_s"])
        rows["stock_rss"].append(stock["peak_rss_bytes"])
        for k in STOCK_STEPS:
            steps[k].append(stock["skin"][k] + stock["skeleton"][k])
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
        for s in manifest["stages"]:
            stages.setdefault(s["name"], []).append(s["seconds"])
        rows["ivb_iso"].append(metrics["skin_surface"]["isosurface"]["seconds"] +
                               metrics["skeleton_surface"]["isosurface"]["seconds"])
        line = (f"  {size} {fmt} repeat {r + 1}: stock {stock['wall_s']:.2f} s (read {stock['read_s']:.2f} s), "
                f"ivorybill {wall:.2f} s (load {stages['load'][-1]:.2f} s)")
        if fmt == "raw":
            # Debian's python3-skimage belongs to the system interpreter, whatever python runs this script.
            sk = json.loads(run(["/usr/bin/python3", Path(__file__).parent / "skimage_marching_cubes.py", ct, skin_hu,
                                 bone_hu]).stdout)
            rows["sk_iso"].append(sk[str(skin_hu)]["seconds"] + sk[str(bone_hu)]["seconds"])
            line += f", isosurface {rows['ivb_iso'][-1]:.2f} s vs scikit-image {rows['sk_iso'][-1]:.2f} s"
        print(line, flush=True)
    med = {k: median(v) for k, v in rows.items() if v}
    result = {
        "size": size, "format": fmt, "file_bytes": ct.stat().st_size, "repeats": repeats,
        "thresholds_hu": [skin_hu, bone_hu],
        "triangles": {"skin": stock["skin"]["triangles"], "skeleton": stock["skeleton"]["triangles"]},
        "median": med,
        "ivorybill_stage_median_s": {k: median(v) for k, v in stages.items()},
        "stock_step_median_s": {"read_s": med["stock_read"], **{k: median(v) for k, v in steps.items()}},
        "speedup_whole": med["stock_wall"] / med["ivb_wall"],
        "speedup_vs_stock_with_huge_pages": med["stock_hp_wall"] / med["ivb_wall"],
        "rss_ratio": med["ivb_rss"] / med["stock_rss"],
        "raw": rows,
    }
    if sk:
        result["voxels"] = sk["voxels"]
        result["speedup_isosurface_vs_skimage"] = med["sk_iso"] / med["ivb_iso"]
    return result


def tables(results, repeats):
    lines = ["| size | encoding | file | stock VTK s (read) | ivorybill s (load) | speed-up | stock+huge pages s | "
             "speed-up | RSS stock | RSS ivorybill | RSS ratio | isosurface s | scikit-image s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        m = r["median"]
        iso = (f"{m['ivb_iso']:.2f} | {m['sk_iso']:.2f}" if "sk_iso" in m else f"{m['ivb_iso']:.2f} | –")
        lines.append(f"| {r['size']} | {r['format']} | {r['file_bytes'] / 1e9:.2f} GB | {m['stock_wall']:.2f} "
                     f"({m['stock_read']:.2f}) | {m['ivb_wall']:.2f} ({r['ivorybill_stage_median_s']['load']:.2f}) | "
                     f"{r['speedup_whole']:.2f}x | {m['stock_hp_wall']:.2f} | "
                     f"{r['speedup_vs_stock_with_huge_pages']:.2f}x | {m['stock_rss'] / 1e9:.2f} GB | "
                     f"{m['ivb_rss'] / 1e9:.2f} GB | {r['rss_ratio']:.2f} | {iso} |")
    # Where the time goes: every ivorybill stage and every stock step, medians.
    for r in results:
        st = r["ivorybill_stage_median_s"]
        sv = r["stock_step_median_s"]
        lines += ["", f"{r['size']} {r['format']}: ivorybill stages (s, median of {repeats}): " +
                  ", ".join(f"{k} {v:.2f}" for k, v in st.items()) + f"; sum {sum(st.values()):.2f}",
                  f"{r['size']} {r['format']}: stock VTK steps (s, skin + skeleton): " +
                  ", ".join(f"{k[:-2]} {v:.2f}" for k, v in sv.items())]
    return "\n".join(lines)


def main():
    global NICE
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", nargs="+", default=["sample", "medium", "thesis"])
    p.add_argument("--formats", nargs="+", default=["raw", "gzip"], choices=["raw", "gzip"])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--data", type=Path, default=BENCH / "data", help="where the phantoms are made and kept")
    p.add_argument("--nice", type=int, default=None, help="run every timed command with this nice level")
    a = p.parse_args()
    run([ROOT / "scripts" / "install_deps.sh", "--bench"])
    run([ROOT / "scripts" / "build.sh", "-j1", "ivorybill", "stock_vtk_reconstruct"])
    if a.nice is not None:
        NICE = ["nice", "-n", str(a.nice)]
    thresholds = {}
    results = [bench_case(a.data, s, f, a.repeats, thresholds) for s in a.sizes for f in a.formats]
    table = tables(results, a.repeats)
    print("\nmedians of", a.repeats, "runs\n" + table)
    BENCH.mkdir(parents=True, exist_ok=True)
    (BENCH / "reconstruct_bench.json").write_text(json.dumps(results, indent=2))
    (BENCH / "reconstruct_bench.md").write_text(table + "\n")


if __name__ == "__main__":
    main()
