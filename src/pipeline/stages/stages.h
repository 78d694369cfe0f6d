// The definitions of the built-in stages, one file each, and the small values they pass on.
#pragma once

#include <string>

#include "pipeline/stage.h"
#include "qa/histogram_plot.h"

namespace ivorybill::pipeline::stages {

// The thresholds and window in use (artifact "thresholds"), whether suggested or set by the user.
struct Thresholds {
  double air_tissue_hu = 0;   // skin surface isovalue
  double tissue_bone_hu = 0;  // skeleton surface isovalue
  double window_level_hu = 0;
  double window_width_hu = 0;
};

StageDefinition load_stage();           // input file/folder -> "volume" (HU)
StageDefinition hu_statistics_stage();  // "volume" -> HU histogram and statistics
StageDefinition thresholds_stage();     // "volume" -> "thresholds" (suggested from the histogram or set)
StageDefinition metal_stage();          // "volume", "thresholds" -> "metal_mask" (pellets and streaks), metal.json
StageDefinition
feather_removal_stage();  // "volume", "thresholds", "skin_mask" -> "skin_mask" without feathers, "feather_mask"
StageDefinition skin_mask_stage();         // "volume", "thresholds" -> "skin_mask"
StageDefinition bone_mask_stage();         // "volume", "thresholds" -> "bone_mask"
StageDefinition skin_surface_stage();      // "volume", "thresholds", "skin_mask" -> "skin_mesh", skin.vtp
StageDefinition skeleton_surface_stage();  // "volume", "thresholds", "bone_mask" -> "skeleton_mesh", skeleton.vtp
// "volume", "skin_mesh", "skeleton_mesh" -> "symmetry_plane", symmetry.json (+ mirrored meshes)
StageDefinition symmetry_stage();
StageDefinition rig_stage();  // "bone_mask", "thresholds" (+ "symmetry_plane"; second pose's scan) -> bones.json,
                              // joints.json, joints.mrk.json, rig.json, bones.seg.nrrd, bones/,
                              // second_pose_bones.seg.nrrd, report/rig_joints.png
// "rig" or a rig.json, joint-angle curves (+ markers) -> "motion_cycle", wingbeat/ (angles, fit, motion.json,
// skeleton.bvh, skeleton.pvd), report plots
StageDefinition wingbeat_stage();
// "motion_cycle", "skin_mesh" (+ "bone_meshes") -> wingbeat/skin_weights.vtp, skin.pvd, specimen.glb, report pictures
StageDefinition skinning_stage();
// "volume", "skin_mask", "bone_mask", "thresholds", "rig" (+ "second_pose") -> "patagium_models";
// patagium/<side>.inp, .msh, .feb, _membrane.vtp, _mesh.vtu; mesh-quality and attachment pictures
StageDefinition patagium_stage();
// "patagium_models" -> patagium/<side>_solved.vtu, _steps.pvd; stretch, stress and chord pictures
StageDefinition patagium_fem_stage();
// "skin_mesh", "skeleton_mesh" -> decimated, repaired, TetGen-checked; *_animation.vtp/.off
StageDefinition animation_mesh_stage();
StageDefinition surface_metrics_stage();  // meshes (+ truth) -> metrics
StageDefinition qa_images_stage();        // everything -> PNG renders, slice overlay, histogram; report images

// The window and thresholds as marks on the HU histogram (the report's SVG and the PNG agree).
qa::HistogramMarks histogram_marks(const Thresholds& thresholds);

}  // namespace ivorybill::pipeline::stages
