# Animation-ready surfaces (thesis ch. 4, the hand work made automatic): metal found and kept out of the
# skin and bone decisions, feathers removed by their thickness, skin and skeleton surfaces smoothed within a
# volume budget, the bilateral plane fitted, then meshes decimated to a vertex count and repaired until they
# are closed, manifold, oriented and pass TetGen's self-intersection check (skin_animation.off, ...).
# Every option not listed has its default; `ivorybill plan` prints them all, resolved.
# A feathered specimen with a pellet to try it on:
#   ivorybill phantom --preset sample --feathers --metal --out runs/phantom_feathers
#   ivorybill run pipelines/animation_mesh.yaml --input runs/phantom_feathers/ct.nrrd --out runs/animation
pipeline: animation_mesh
description: CT to closed, manifold, self-intersection-free skin and skeleton meshes for rigging and FEM
input: ../data_samples/phantom_sample/tucked/ct.nrrd   # truth.json beside it is found and used
stages:
  load: {}
  hu_statistics: {}
  thresholds: {}
  metal:
    metal_hu: 2000            # lead sits at the top of the HU range (+3071); bone stays near +1000
  skin_mask:
    fill_holes: true
    min_island_mm3: 50
  feather_removal:
    min_thickness_mm: 0.8     # vanes are 0.3 mm sheets; the patagium (1.2 mm) stays
    edits_file: ""            # keep/erase regions applied after the removal (docs/mask_edits.md)
  bone_mask:
    min_island_mm3: 5
  skin_surface:
    method: flying_edges      # or openvdb, or contour_tiling (thesis 4.2.1)
    smoothing_iterations: 20
    volume_budget: 0.005      # smoothing may change the enclosed volume by 0.5 % at most
    decimate_reduction: 0     # decimation to a vertex count happens in animation_mesh
  skeleton_surface:
    method: flying_edges
    smoothing_iterations: 20
    volume_budget: 0.005
    decimate_reduction: 0
  symmetry:
    mirror: none              # left_from_right replaces the (damaged) left side by the mirrored right
  animation_mesh:
    skin_target_vertices: 20000
    skeleton_target_vertices: 30000
    tetgen_check: true        # TetGen -d on each mesh: any self-intersection is an error
  surface_metrics:
    compare_with_truth: true
  qa_images:
    all_views: true
    slices_per_axis: 3        # the outlines show skin, bone, feathers removed and metal
