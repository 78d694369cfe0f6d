// The pectoral girdle's spread over the wingbeat: the furcula is a spring whose upper (clavicular) ends part
// as the humerus rises and close as it falls, so the shoulders move apart and back (thesis 5.2.1; Jenkins,
// Dial & Goslow 1988, Science 241:1495). A function of the humeral elevation only, scaled to the specimen by
// its own rest gap (docs/kinematics_curves.md says why).
#pragma once

namespace ivorybill::motion {

struct GirdleOptions {
  // The starling's furcula, Jenkins, Dial & Goslow 1988 (as reported by the Los Angeles Times, 19 Sep 1988): its
  // upper ends are 11-12 mm apart at rest and 18-20 mm when the wings descend. Midpoints of the quoted ranges [Q].
  double starling_rest_gap_mm = 11.5;
  double starling_spread_gap_mm = 19.0;
  // The elevations (deg above the horizontal) at which the furcula is at rest and fully spread. At or below
  // the first the gap is the rest gap, at or above the second the spread gap, smoothly in between. Rest: the
  // humerus horizontal, as folded against the body [E]. Spread: 85 deg, the humeral elevation at the onset of
  // the downstroke (Dial, Goslow & Jenkins 1991, 80-90 deg [Q]), the highest the wingbeat raises it [E].
  double rest_elevation_deg = 0.0;
  double spread_elevation_deg = 85.0;
  // The elevation of the pose the rig was built in: the shoulders are where the rig has them there, so the
  // shoulder offsets are zero at it [E: the horizontal rest].
  double reference_elevation_deg = 0.0;
  // How the coracoid follows its shoulder (rig_pose.h). swing: it turns about its sternal end, a strut on the
  // sternum (the shoulder swings outward and a little toward the sternum); slide: it moves rigidly outward with
  // the shoulder, its sternal end sliding along the sternum (the shoulders move only outward).
  enum class Coracoid { swing, slide };
  Coracoid coracoid = Coracoid::swing;
};

class GirdleModel {
 public:
  // specimen_rest_gap_mm: the distance between the specimen's furcula upper ends at rest (measured on the CT
  // or the bone surfaces). ConfigError when it or an option is non-finite, not positive where it must be,
  // or the spread is not wider than the rest (or its elevation not above the rest elevation).
  explicit GirdleModel(double specimen_rest_gap_mm, const GirdleOptions& options = {});

  // The specimen's furcula gap: rest_gap * gap_starling(e) / gap_starling_rest. C1 and non-decreasing in e.
  double furcula_gap_mm(double humeral_elevation_deg) const;
  double furcula_gap_slope_mm_per_deg(double humeral_elevation_deg) const;
  // How far each shoulder moves laterally (outward positive) from the rig's pose: half the change of gap
  // from the reference elevation.
  double shoulder_offset_mm(double humeral_elevation_deg) const;

  double rest_gap_mm() const { return rest_gap_mm_; }
  double spread_gap_mm() const {
    return rest_gap_mm_ * options_.starling_spread_gap_mm / options_.starling_rest_gap_mm;
  }
  const GirdleOptions& options() const { return options_; }

 private:
  double rest_gap_mm_;
  GirdleOptions options_;
};

}  // namespace ivorybill::motion
