// The phantom: a synthetic woodpecker-like CT specimen whose truth is known exactly (docs/phantom.md).
//
// make_phantom builds the rig (specimen.h) in the requested pose, writes the truth document (joints,
// bones, solid parts as SDF primitives, tissue volumes integrated from the SDFs), then renders the CT
// and label maps *from the truth document* (SpecimenTruth), so file and volume cannot disagree.
// Units: mm and HU; frame: LPS (volume direction identity, the scan centre at LPS (0, 0, 0)).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"
#include "phantom/model.h"
#include "phantom/specimen.h"
#include "phantom/volumes.h"

namespace ivorybill::phantom {

enum class Preset { tiny, sample, medium, thesis };  // medium: half the thesis resolution (benchmarks)
Preset parse_preset(const std::string& s);           // throws ConfigError listing allowed values
std::string to_string(Preset p);

// Nominal HU per tissue (thesis ch. 4; docs/references.md, "Hounsfield scale"): air -1000 [Q]; soft tissue +60, the
// middle of +40...+80 [Q]; bone cortex +1000, "bone up to about +1000" [Q]; feather keratin +40, skin-like
// ("feathers and skin have nearly the same density" [Q]); patagium is skin: +60; metal at the top of the
// HU range, +3071 [Q].
inline constexpr double hu_air = -1000.0, hu_soft_tissue = 60.0, hu_bone = 1000.0, hu_feather = 40.0,
                        hu_patagium = 60.0, hu_metal = 3071.0;
inline constexpr int hu_min = -1024, hu_max = 3071;
double nominal_hu(Tissue t);

struct PhantomOptions {
  Preset preset = Preset::sample;
  Pose pose = Pose::tucked;
  bool feathers = false;   // remiges and rectrices as thin sheets of skin-like density
  bool metal = false;      // a lead pellet in the left wing, with streak artefacts
  std::uint64_t seed = 1;  // noise seed: same options -> bit-identical volume
  // Standard deviation of the CT noise, HU. 20 HU is typical of specimen CT at these voxel sizes [E]:
  // soft tissue (+60) stays ~50 sigma from air, so thresholds behave as on the real scan, while the noise
  // is large enough that smoothing and threshold choices matter.
  double noise_hu = 20.0;
  // A member of the phantom family (variation.h); the default is the bundled specimen. With a voxel size, the scan
  // grid is that size, framing the specimen with a margin, instead of the preset's grid; the preset still sets the
  // partial-volume sampling and the truth integration.
  Variation variation;
  std::string validate() const;  // "" when valid, else what is wrong
};

// Scan grid and sampling of a preset/pose (documented in docs/phantom.md).
struct PresetSpec {
  ImageGeometry geometry;         // direction identity; centred on LPS (0, 0, 0)
  double specimen_scale = 1.0;    // rig scale; 1 in every preset (all presets scan the same specimen)
  double shell_scale = 1.0;       // cortical thickness scale on top of specimen_scale
  int subsamples = 4;             // partial-volume sub-samples per axis in voxels crossed by a surface
  double psf_sigma_voxels = 0.5;  // Gaussian PSF sigma along each axis, in voxels of that axis
  VolumeIntegrationOptions integration;
};
PresetSpec preset_spec(Preset preset, Pose pose);

// The scan grid of a variant with its own voxel size: in-plane `voxel_mm`, slices `slice_ratio` times that, covering
// `specimen` (mm LPS) with a margin of 6 mm or 4 voxels, whichever is larger.
ImageGeometry framing_geometry(const Aabb& specimen, double voxel_mm, double slice_ratio);

struct Phantom {
  Volume ct;             // HU, int16
  LabelMap tissue;       // Tissue of the voxel centre
  LabelMap bones;        // id of the bone enclosing the voxel centre, cortex and cavity (0 = no bone);
                         // ids listed in truth["bones"]
  nlohmann::json truth;  // the truth document (docs/phantom.md)
};

Phantom make_phantom(const PhantomOptions& options, const ProgressCallback& progress = {});

// Truth evaluation from the truth document alone, so later stages can measure against a truth.json.
class SpecimenTruth {
 public:
  static SpecimenTruth from_json(const nlohmann::json& truth);  // throws InvalidInputError naming the field

  // Signed distance to the skin surface, mm (< 0 inside): min over soft-tissue, patagium, metal parts and
  // the outer surfaces of bone parts. Exact outside; inside, a lower bound of the depth; Lipschitz-1.
  double skin_signed_distance(const glm::dvec3& p_mm) const { return parts_.skin_distance(p_mm); }
  // Signed distance to bone material (cortical shells of hollow bones, whole solid bones), mm.
  double bone_signed_distance(const glm::dvec3& p_mm) const { return parts_.bone_distance(p_mm); }
  // Signed distance to the bones' envelope (outer surfaces: cortex and cavity inside), mm; the surface whose
  // inside the `bones` label map and volumes.bone_enclosed_mm3 describe.
  double bone_envelope_signed_distance(const glm::dvec3& p_mm) const { return parts_.bone_envelope_distance(p_mm); }
  // Tissue label and bone id at a point (the rule of model.h), as in the label maps.
  PointInfo classify(const glm::dvec3& p_mm) const { return parts_.evaluate(p_mm); }

  const std::vector<JointTruth>& joints() const { return joints_; }
  const std::vector<BoneTruth>& bones() const { return bones_; }
  glm::dvec3 joint_centre(const std::string& name) const;  // mm LPS; throws InvalidInputError if unknown
  const BoneTruth& bone(const std::string& name) const;    // throws InvalidInputError if unknown
  const BoneTruth& bone(int id) const;
  double bone_length(const std::string& name) const { return bone(name).length_mm; }
  const PartSet& parts() const { return parts_; }
  const ImageGeometry& scan_geometry() const { return geometry_; }
  int max_bone_id() const;

 private:
  std::vector<JointTruth> joints_;
  std::vector<BoneTruth> bones_;
  PartSet parts_;
  ImageGeometry geometry_;
};

}  // namespace ivorybill::phantom
