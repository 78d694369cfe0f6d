// How well a solved membrane predicts the second scan: the distances from the solved nodes to the fold the
// second scan shows, beside the distances from the nodes carried by one rigid motion (the best fit, in the least
// squares sense, of the attachments' prescribed motion), which is what a model without mechanics would predict.
// The solve earns its place where the first is smaller.
#pragma once

#include <cstddef>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "fem/fem_model.h"

namespace ivorybill::fem {

struct DistanceSummary {
  std::size_t points = 0;
  double mean_mm = 0.0, median_mm = 0.0, p95_mm = 0.0, max_mm = 0.0;
  nlohmann::json to_json() const;
};

// The distance from each of `from` to the nearest of `to` (exact, through a uniform grid over `to`).
// InvalidInputError when `to` is empty or a point is not finite.
std::vector<double> nearest_distances(const std::vector<glm::dvec3>& from, const std::vector<glm::dvec3>& to);
DistanceSummary summarise_distances(std::vector<double> distances_mm);

// Every node moved by the rigid motion that best carries the nodes `step` prescribes onto their targets
// (Umeyama's least-squares fit without scale over all prescribed nodes). InvalidInputError when the step
// prescribes fewer than three nodes or they are collinear (the motion is not determined).
std::vector<glm::dvec3> rigidly_carried_nodes(const FemModel& model, const LoadStep& step);

}  // namespace ivorybill::fem
