#include "motion/wingbeat.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "motion/body_angles.h"
#include "motion/rig_pose.h"

namespace ivorybill::motion {

namespace {

const char* side_prefix(rig::Side s) { return s == rig::Side::left ? "l_" : "r_"; }

glm::dvec3 lateral(const rig::SpecimenAxes& axes, rig::Side s) { return s == rig::Side::left ? axes.left : -axes.left; }

double chord_at(const WingChain& chain, double elbow_turn_deg) {
  WingAngles a{};
  a[static_cast<int>(WingDof::elbow_z)] = elbow_turn_deg;
  const auto w = chain.world(a);
  return glm::length(glm::dvec3(w[static_cast<int>(WingJoint::wrist)][3]) -
                     glm::dvec3(w[static_cast<int>(WingJoint::shoulder)][3]));
}

// The thesis's four poses of the patagium chain by the elbow alone (the chord depends on nothing else): fully
// extended and fully flexed at the elbow's limits, the rest pose, and "slightly tucked" a quarter of the way from
// full extension to full flexion. A rig scanned at a limit (folded, or spread at full extension) has its rest
// chord equal to that pose's: the chain needs four distinct chords, so the extreme pose is moved 3 % beyond
// the others.
PatagiumPoseChords pose_chords(const WingChain& chain) {
  const rig::AngleRange r = chain.limits(static_cast<int>(WingDof::elbow_z));
  const double a = chord_at(chain, r.min_deg), b = chord_at(chain, r.max_deg);
  const double extended_turn = a > b ? r.min_deg : r.max_deg, flexed_turn = a > b ? r.max_deg : r.min_deg;
  PatagiumPoseChords c;
  c.rest_mm = chord_at(chain, 0.0);
  c.slightly_tucked_mm = chord_at(chain, extended_turn + 0.25 * (flexed_turn - extended_turn));
  c.max_extension_mm = std::max({a, b, 1.03 * c.rest_mm, 1.03 * c.slightly_tucked_mm});
  c.fully_tucked_mm = std::min({a, b, 0.97 * c.rest_mm, 0.97 * c.slightly_tucked_mm});
  if (std::abs(c.slightly_tucked_mm - c.rest_mm) < 1e-3 * c.rest_mm) c.slightly_tucked_mm *= 1.01;
  return c;
}

std::vector<glm::dvec3> girdle_offsets(const rig::Rig& rig, const WingChain& chain, const GirdleModel& girdle,
                                       const std::vector<double>& elevation) {
  const glm::dvec3 outward = lateral(rig.axes, chain.side());
  std::vector<glm::dvec3> out;
  for (double e : elevation)
    out.push_back(girdle_shoulder_offset(rig, chain, girdle.shoulder_offset_mm(e), outward, girdle.options().coracoid));
  return out;
}

}  // namespace

std::vector<WingAngles> prior_from_curves(const WingChain& chain, const rig::SpecimenAxes& axes,
                                          const JointAngleCurves& curves, std::size_t frames) {
  std::vector<WingAngles> prior;
  constexpr double kTolDeg = 1e-6;
  for (std::size_t f = 0; f < frames; ++f) {
    const double phase = static_cast<double>(f) / static_cast<double>(frames);
    WingAngles a = rig_angles_from_body(chain, axes, curves.body_angles(phase));
    for (int d = 0; d < kWingDofCount; ++d) {
      const rig::AngleRange r = chain.limits(d);
      double& v = a[static_cast<std::size_t>(d)];
      if (v < r.min_deg - kTolDeg || v > r.max_deg + kTolDeg)
        throw InvalidInputError(fmt::format(
            "wingbeat: the curves '{}' at phase {:.4f} (frame {}) need {} ({}) = {:.2f} deg, outside the rig's limits "
            "[{:.2f}, {:.2f}] deg (docs/rig.md, Limits); edit the curves or the rig's limits",
            curves.name, phase, f, chain.dof_name(d), wing_dof_info(d).description, v, r.min_deg, r.max_deg));
      v = std::clamp(v, r.min_deg, r.max_deg);
    }
    prior.push_back(a);
  }
  return prior;
}

WingMarkers markers_from_angles(const WingChain& chain, const std::vector<WingAngles>& angles,
                                const std::vector<glm::dvec3>& offsets) {
  WingMarkers m;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t f = 0; f < angles.size(); ++f) {
    const glm::dvec3 off = offsets.empty() ? glm::dvec3(0.0) : offsets[f];
    std::array<glm::dvec3, kWingPointCount> fr;
    for (int p = 0; p < kWingPointCount; ++p) {
      const bool tip = p == static_cast<int>(WingPoint::wingtip);
      fr[static_cast<std::size_t>(p)] =
          tip && !chain.has_wingtip() ? glm::dvec3(nan) : chain.point(angles[f], static_cast<WingPoint>(p), off);
    }
    m.frames.push_back(fr);
  }
  return m;
}

Wingbeat fit_wingbeat(const rig::Rig& rig, const JointAngleCurves& curves,
                      const std::map<rig::Side, WingMarkers>& markers, const WingbeatOptions& options) {
  if (options.frames < 3)
    throw ConfigError(fmt::format("wingbeat: frames {} per cycle; at least 3 are needed", options.frames));
  Wingbeat out;
  std::vector<WingChain> chains;
  for (rig::Side s : options.sides) chains.emplace_back(rig, s, /*need_wingtip=*/false);

  if (options.girdle) {
    const int l = rig.index("l_shoulder"), r = rig.index("r_shoulder");
    if (l < 0 || r < 0)
      throw InvalidInputError(fmt::format("wingbeat: the girdle needs both shoulders; the rig lacks '{}'",
                                          l < 0 ? "l_shoulder" : "r_shoulder"));
    // The furcula's upper ends sit at the shoulders (as the rig aims the furcula at their midpoint): the rig's
    // shoulder spacing stands for the rest gap, and the scanned pose for the girdle at rest.
    GirdleOptions go = options.girdle_options;
    go.reference_elevation_deg = go.rest_elevation_deg;
    out.girdle.emplace(glm::length(rig.joint("l_shoulder").centre - rig.joint("r_shoulder").centre), go);
  }

  RigPoseFrames poses(options.frames);
  for (const WingChain& chain : chains) {
    WingFit wf;
    wf.side = chain.side();
    wf.prior = prior_from_curves(chain, rig.axes, curves, options.frames);
    for (std::size_t f = 0; f < options.frames; ++f)
      wf.prior_elevation.push_back(curves.body_angles(static_cast<double>(f) / options.frames).elevation_deg);
    if (out.girdle) wf.shoulder_offsets = girdle_offsets(rig, chain, *out.girdle, wf.prior_elevation);
    const auto m = markers.find(chain.side());
    wf.markers_from_curves = m == markers.end();
    wf.markers = wf.markers_from_curves ? markers_from_angles(chain, wf.prior, wf.shoulder_offsets) : m->second;
    if (wf.markers.frames.size() != options.frames)
      throw InvalidInputError(fmt::format("wingbeat: {} marker frames for the {} wing; the cycle has {} frames",
                                          wf.markers.frames.size(), side_prefix(chain.side()), options.frames));
    CycleIkOptions ik = options.ik;
    ik.shoulder_offsets = wf.shoulder_offsets;
    wf.fit = fit_cycle(chain, wf.markers, wf.prior, ik);
    if (out.girdle && !wf.markers_from_curves) {
      // The girdle follows the humerus: once more with the offsets of the fitted elevation.
      std::vector<double> fitted;
      for (std::size_t f = 0; f < options.frames; ++f)
        fitted.push_back(body_angles_from_rig(chain, rig.axes, wf.fit.angles[f]).elevation_deg);
      wf.shoulder_offsets = girdle_offsets(rig, chain, *out.girdle, fitted);
      ik.shoulder_offsets = wf.shoulder_offsets;
      wf.fit = fit_cycle(chain, wf.markers, wf.prior, ik);
    }
    if (options.baseline) wf.baseline = fit_frames(chain, wf.markers, wf.prior, ik);
    for (std::size_t f = 0; f < options.frames; ++f) {
      const glm::dvec3 off = wf.shoulder_offsets.empty() ? glm::dvec3(0.0) : wf.shoulder_offsets[f];
      wf.fitted_body.push_back(body_angles_from_rig(chain, rig.axes, wf.fit.angles[f], off));
      add_wing_pose(rig, chain, wf.fit.angles[f], off, options.girdle_options.coracoid, poses[f]);
    }
    out.wings.push_back(std::move(wf));
  }

  out.cycle = rest_cycle(rig, options.frames, options.period_s);
  for (std::size_t f = 0; f < options.frames; ++f) out.cycle.world[f] = pose_rig(rig, poses[f]);
  if (options.patagium_chain)
    for (const WingChain& chain : chains) {
      PatagiumChain pc(pose_chords(chain), options.chain_options);
      append_patagium_chain(out.cycle, chain.prefix(), pc);
      out.chains.emplace(chain.prefix(), std::move(pc));
    }
  return out;
}

}  // namespace ivorybill::motion
