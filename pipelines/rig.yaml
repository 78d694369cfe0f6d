# Reconstruction, then the skeleton split into named bones and joint centres fitted to their articular
# contact (Ceres sphere/ellipsoid and hinge fits), with joints.json, joints.mrk.json (3D Slicer), bones.json
# and, when the centres allow it, rig.json. Landmarks (one Slicer markup point per bone, named as the bones:
# l_humerus, r_ulna, ...) seed the bone separation:
#   ivorybill run pipelines/rig.yaml --set rig.landmarks=bones.mrk.json
# The second pose (--set rig.second_pose=SPREAD.nrrd) is recorded; functional fits across poses are not
# implemented yet (the run says so). On coarse scans the wing bones' thin shells need the hysteresis mask.
pipeline: rig
description: CT to skin and skeleton surfaces, named bones and geometric joint centres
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
    thin_cortex_low_hu: 250   # keep sub-voxel cortical shells connected to bone (the humerus at 1 mm voxels)
  skin_surface:
    method: flying_edges      # or openvdb
    smoothing_iterations: 20
    decimate_reduction: 0.5   # keep half the triangles (0.9 keeps 10%: -0.7% skin volume on the sample)
  skeleton_surface:
    method: flying_edges
    smoothing_iterations: 20
    decimate_reduction: 0.5
  symmetry: {}                # the midsagittal plane tells left from right
  rig:
    landmarks: ""             # 3D Slicer markups (.mrk.json or .fcsv), one point per bone; empty: automatic naming
    second_pose: ""           # the other pose's scan (recorded; functional fits not implemented yet)
  surface_metrics:
    compare_with_truth: true  # distances and volume errors against truth.json when there is one
  qa_images:
    all_views: true           # dorsal, ventral, both lateral, anterior, posterior
    slices_per_axis: 3        # axial, coronal and sagittal slices with the mask outlines
