// The folder the pipeline and sweep targets read their input from: a small NRRD scan "ct.nrrd" (what the
// seeds' `input:` names) and "base.yaml", the reconstruction pipeline of pipelines/ reading that scan (what
// the sweep seeds' `pipeline:` names).
#pragma once

#include <filesystem>

namespace ivorybill::fuzz {

// work_dir()/config, filled on first use.
const std::filesystem::path& config_dir();

}  // namespace ivorybill::fuzz
