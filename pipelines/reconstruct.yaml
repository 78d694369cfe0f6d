# The main job (thesis ch. 4): CT in, skin and skeleton surfaces out, measured and pictured.
# Every option is listed with its default; `ivorybill plan` prints them all, resolved.
pipeline: reconstruct
description: CT volume to skin and skeleton surfaces, with metrics against the truth when there is one
input: ../data_samples/phantom_sample/tucked/ct.nrrd   # truth.json beside it is found and used
stages:
  load:
    format: auto              # nrrd, metaimage, nifti, vti, dicom (folder), tiff (folder or pattern), raw
  hu_statistics:
    bin_width_hu: 10          # HU per histogram bin
  thresholds:
    air_tissue_hu: ~          # empty: suggested from the histogram (midway between air and soft-tissue peaks)
    tissue_bone_hu: ~         # empty: suggested (midway between the soft-tissue peak and the bone level)
    window_level_hu: 40
    window_width_hu: 1000
  skin_mask:
    fill_holes: true          # the air inside pneumatized bones is inside the bird
    min_island_mm3: 50
  bone_mask:
    min_island_mm3: 5         # keep every bone; drop specks
  skin_surface:
    method: flying_edges      # or openvdb
    smoothing_iterations: 20
    decimate_reduction: 0.5   # keep half the triangles (0.9 keeps 10%: -0.7% skin volume on the sample)
  skeleton_surface:
    method: flying_edges
    smoothing_iterations: 20
    decimate_reduction: 0.5
  surface_metrics:
    compare_with_truth: true  # distances and volume errors against truth.json when there is one
  qa_images:
    all_views: true           # dorsal, ventral, both lateral, anterior, posterior
    slices_per_axis: 3        # axial, coronal and sagittal slices with the mask outlines
