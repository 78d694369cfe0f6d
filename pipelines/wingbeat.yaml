# The wingbeat: the CT reconstructed, the skeleton split into named bones, joint centres fitted and the rig built
# (as pipelines/rig.yaml), then the rig moved through a wingbeat cycle (docs/wingbeat.md). The joint-angle curves
# of the starling (Dial, Goslow & Jenkins 1991) are the prior; without a marker file the wrist, wingtip and elbow
# paths are made by forward kinematics of the curves on this rig, then fitted back over the whole cycle. With a
# motion-capture record:
#   ivorybill run pipelines/wingbeat.yaml --set wingbeat.markers=pigeon.trc \
#       --set 'wingbeat.marker_names={l_wrist: LWR, l_wingtip: LTIP, l_shoulder: LSHO, r_shoulder: RSHO, dorsal: BACK}' \
#       --set wingbeat.marker_frame=lab
# The motion apart from reconstruction errors: the rig of the phantom's true joint centres,
#   ivorybill run pipelines/wingbeat.yaml --set wingbeat.rig_file=../data_samples/phantom_sample/tucked/truth_rig.json
# Outputs under wingbeat/: joint_angles.csv, markers_fit.csv, motion.json, skeleton.bvh (Blender), skeleton.pvd
# (ParaView; `ivorybill view wingbeat/skeleton.pvd` plays it), paths.trc; plots and a filmstrip in the report.
# Then the skin moves with it (docs/skinning.md): bone-heat weights with roll joints along the humerus and
# forearm, every frame skinned -> skin_weights.vtp (paint it and give it back as skinning.weights_file),
# skin.pvd, specimen.glb (glTF 2.0, checked by the Khronos validator).
pipeline: wingbeat
description: CT to skin and skeleton surfaces, the rig, its wingbeat fitted over the whole cycle, and the skin moved with it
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
    second_pose_min_island_mm3: 5         # as bone_mask.min_island_mm3
    second_pose_thin_cortex_low_hu: 250   # as bone_mask.thin_cortex_low_hu
    mirror: none              # left_from_right: the rig's left side mirrored from the right (the real left wing held lead)
    picture: true             # report/rig_joints.png: bones coloured per bone, joint centres as spheres of radius sd
  animation_mesh:              # the skin decimated, repaired (CGAL) and TetGen-checked for skinning
    skin_target_vertices: 20000
    skeleton_target_vertices: 30000
    tetgen_check: true
  wingbeat:
    rig_file: ""              # a rig.json instead of the rig stage's (e.g. the phantom's truth_rig.json)
    curves: ../data_samples/kinematics/dial1991_starling.yaml
    markers: ""               # .trc or .csv; empty: paths made by forward kinematics of the curves on this rig
    marker_frame: body        # lab: turned into the body frame from both shoulder markers and a dorsal one
    cycles: average           # several wingbeats in the record: period found, cut, phase-averaged
    frames: 120
    marker_sd_mm: 0.5
    prior_sd_deg: 30          # how far the fit may stray from the curves
    smoothness_sd_deg: 1.0
    girdle: true
    girdle_coracoid: swing    # the coracoid turns on the sternum; slide: it moves rigidly (lab records, docs/marker_data.md)
    patagium_chain: true
  skinning:
    weights: bone_heat        # Baran & Popovic 2007; nearest_bone; file (weights_file: a painted skin_weights.vtp)
    weights_file: ""
    roll_joints: 3            # along the humerus and the forearm: their twist spread, no candy wrapper
    trunk_surfaces: true      # the sternum's, spine's and synsacrum's surfaces heat the body's skin (docs/skinning.md)
    method: linear_blend      # or dual_quaternion (skin.pvd; the glTF is linear-blend)
    gltf: true                # wingbeat/specimen.glb: skin, bones, the animation (Blender, three.js, ParaView)
