#!/usr/bin/env bash
# Collects the seed corpora of the fuzz targets (tests/fuzz) into OUT/<target>/ (default build-fuzz/corpus):
# the small generated inputs of tests/fuzz/make_seeds.py, the head of the bundled marker paths, the materials files
# of configs/materials, and the repository's pipeline and sweep files with their input and base pipeline pointed
# at the files the config targets keep beside their input (tests/fuzz/config_fixture.h). Nothing here is
# committed: the folder is rebuilt from the repository each time. Takes a second.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/build-fuzz/corpus}"
rm -rf "$out"
mkdir -p "$out"
python3 "$root/tests/fuzz/make_seeds.py" "$out"

mkdir -p "$out/trc" "$out/pipeline_config" "$out/sweep_config" "$out/patagium_materials"
cp "$root"/configs/materials/*.yaml "$out/patagium_materials/"
# Not the sample's volumes: its CT is 10 MB, and its label maps (20 and 39 kB of gzip) inflate to 10 MB,
# which would slow the NRRD target from hundreds of executions a second to a few.
for trc in "$root"/data_samples/*/*.trc; do
  head -n 16 "$trc" >"$out/trc/$(basename "$trc" .trc)_head.trc"
done
for p in "$root"/pipelines/*.yaml; do
  sed -E 's|^input:.*|input: ct.nrrd|; s|^truth:.*||' "$p" >"$out/pipeline_config/$(basename "$p")"
done
for s in "$root"/configs/*.yaml; do
  sed -E 's|^pipeline:.*|pipeline: base.yaml|; s|^inputs:.*|inputs: [ct.nrrd, "c*.nrrd"]|' "$s" \
    >"$out/sweep_config/$(basename "$s")"
done
cat >"$out/sweep_config/zip_and_range.yaml" <<'YAML'
sweep: zipped
pipeline: base.yaml
inputs: [ct.nrrd]
set: {qa_images.all_views: false, load.format: nrrd}
grid:
  skin_surface.smoothing_iterations: {from: 0, to: 30, step: 10}
zip:
  skin_surface.decimate_reduction: [0.3, 0.5]
  skeleton_surface.decimate_reduction: [0.3, 0.5]
max_runs: 100
results: {metrics: [surface_metrics.truth.skin.distance.p95_mm]}
slurm: {partition: "", time: "01:00:00", mem_mb: 0, cpus: 2, throttle: 0}
cache: {dir: "", max_gb: 20}
YAML
echo "fuzz_corpus: $(find "$out" -type f | wc -l) seeds in $out"
