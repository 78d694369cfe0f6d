# The patagium as an FEM model (docs/patagium.md): the rig's joint centres find each wing's skin fold in the
# CT; its slab is meshed by TetGen and written as patagium/<side>.inp (CalculiX), .msh (Gmsh 4.1), .feb (FEBio 4.0)
# and _mesh.vtu (ParaView). With a scan of a second pose (rig.second_pose), the rig carries its joint centres into
# that scan, the attachments move with the bones, patagium_fem solves the model (patagium/<side>_solved.vtu,
# _steps.pvd) and compares the solved membrane with the fold the second scan shows. For the sample in both poses:
#   ivorybill phantom --preset sample --pose spread --out runs/spread
#   ivorybill run pipelines/patagium.yaml --out runs/patagium --set rig.second_pose=runs/spread/ct.nrrd
# Without a second pose the models are written unloaded and patagium_fem warns that it solved nothing.
# Every option not listed has its default; `ivorybill plan` prints them all, resolved.
pipeline: patagium
description: CT to the rig, then each wing's patagium as an FEM model (CalculiX, Gmsh, FEBio, ParaView), solved into a second pose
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
  patagium:
    sides: both
    max_thickness_mm: 3       # thinner than this across the joint triangle is the fold; the arm's flesh is thicker
    thickness_mm: ~           # empty: the fold's measured partial-volume thickness (median)
    edge_thicknesses: 1.5     # mid-surface edges of 1.5 thicknesses
    tetgen_time_limit_s: 600  # per wing; TetGen is stopped past it
    materials: ../configs/materials/patagium.yaml  # shear and bulk moduli per element set, with their sources
    max_step_deg: 15          # load steps along each bone's arc
    second_pose_joints: ""    # markups of the second pose's joint centres; empty: the rig stage's (rig.second_pose)
    second_pose_scan: ""      # the second pose's scan, for the comparison; empty: rig.second_pose
  patagium_fem:
    time_limit_s: 1800        # per wing
  surface_metrics:
    compare_with_truth: true  # distances and volume errors against truth.json when there is one
  qa_images:
    all_views: true           # dorsal, ventral, both lateral, anterior, posterior
    slices_per_axis: 3        # axial, coronal and sagittal slices with the mask outlines
