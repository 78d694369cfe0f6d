#include "pipeline/stages/rig_input.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ivorybill::pipeline::stages {

OptionSpec rig_file_option() {
  return input_path_option("rig_file",
                           "a rig.json (edited, or made from a phantom's truth) instead of the rig stage's rig");
}

rig::Rig read_rig(StageContext& c, const char* stage) {
  const std::string file = c.options.text("rig_file");
  if (file.empty()) {
    if (!c.artifacts.has("rig"))
      throw InvalidInputError(fmt::format(
          "{}: no rig: the rig stage built none (see its warnings) and {}.rig_file is empty; run the rig stage "
          "first or give a rig.json",
          stage, stage));
    return c.artifacts.get<rig::Rig>("rig");
  }
  const auto j = nlohmann::json::parse(read_file(file), nullptr, false);
  if (j.is_discarded()) throw InvalidInputError(fmt::format("{}: rig_file is not valid JSON", file));
  if (j.value("schema", "") != "ivorybill.rig/1")
    throw InvalidInputError(fmt::format("{}: schema {} is not \"ivorybill.rig/1\"", file,
                                        j.contains("schema") ? j.at("schema").dump() : "(missing)"));
  try {
    return rig::rig_from_json(j);
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(fmt::format("{}: {}", file, e.what()));
  }
}

}  // namespace ivorybill::pipeline::stages
