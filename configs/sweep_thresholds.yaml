# The skin threshold against surface smoothing on the bundled sample (issue 7's example): 4 x 4 = 16 runs
# of the reconstruction pipeline. docs/sweeps.md explains every key.
#
#   ivorybill sweep configs/sweep_thresholds.yaml --out runs/sweep_thresholds --dry-run
#   ivorybill sweep configs/sweep_thresholds.yaml --out runs/sweep_thresholds --jobs 2
#
# The histogram suggests -471 HU for air/tissue on this sample (metrics.json: thresholds.suggested); the four
# thresholds sit 50 HU apart around it. Each one gives a single closed skin at every smoothing setting
# (measured one run each: -600..-425 HU at 0 and 30 iterations). Above about -375 HU the thin parts of
# the skin break apart (-375 HU, 30 iterations: 11 components; -300 HU: 9), so the sweep stops short of that.
sweep: thresholds
description: skin threshold (air/tissue HU) against windowed-sinc smoothing of the skin surface, sample phantom
pipeline: ../pipelines/reconstruct.yaml   # its input, the bundled sample with truth.json beside it, is used
set:
  qa_images.all_views: false              # dorsal and left lateral views are enough to compare runs
grid:
  thresholds.air_tissue_hu: [-575, -525, -475, -425]
  skin_surface.smoothing_iterations: {from: 0, to: 30, step: 10}
results:
  metrics:
    - surface_metrics.truth.skin.distance.p95_mm
    - surface_metrics.truth.skin.distance.mean_mm
    - surface_metrics.truth.skin.volume_error_percent
    - surface_metrics.skin.components
    - surface_metrics.skin.triangles
