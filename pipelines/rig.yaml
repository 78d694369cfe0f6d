# Reconstruction, then the skeleton split into named bones and joint centres fitted to their articular
# contact (Ceres sphere/ellipsoid and hinge fits), with joints.json, joints.mrk.json (3D Slicer), bones.json,
# rig.json (root at the sternum's centroid) and report/rig_joints.png. Landmarks (one Slicer markup point per
# bone, named as the bones: l_humerus, r_ulna, ...) seed the bone separation:
#   ivorybill run pipelines/rig.yaml --set rig.landmarks=bones.mrk.json
# A second scan of the specimen in another pose adds functional fits: each wing bone is registered between
# the poses (point-to-plane ICP), SCoRE (shoulder) and SARA (elbow, wrist) give the rotation axis of each
# joint, combined with the geometric centre by their covariances ("centre" in joints.json; the geometric and
# functional estimates beside it):
#   ivorybill run pipelines/rig.yaml --input TUCKED.nrrd --set rig.second_pose=SPREAD.nrrd
# With one scan only the geometric fits run. The second scan's bone mask is made as bone_mask's with the
# rig stage's second_pose_* options, set below to bone_mask's values: change them together.
# On coarse scans the wing bones' thin shells need the hysteresis mask.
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
    second_pose: ""           # the other pose's scan: functional fits (SCoRE/SARA) combined with the geometric ones
    separation_mask: auto     # thresholded | solid | auto: both separated, the one with more named wing bones kept
    second_pose_min_island_mm3: 5         # as bone_mask.min_island_mm3
    second_pose_thin_cortex_low_hu: 250   # as bone_mask.thin_cortex_low_hu
    mirror: none              # left_from_right: the rig's left side mirrored from the right (the real left wing held lead)
    picture: true             # report/rig_joints.png: bones coloured per bone, joint centres as spheres of radius sd
  surface_metrics:
    compare_with_truth: true  # distances and volume errors against truth.json when there is one
  qa_images:
    all_views: true           # dorsal, ventral, both lateral, anterior, posterior
    slices_per_axis: 3        # axial, coronal and sagittal slices with the mask outlines
