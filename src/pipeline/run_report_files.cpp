#include "pipeline/run_report_files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/contained_path.h"
#include "core/error.h"
#include "core/hash.h"
#include "pipeline/option_schema.h"
#include "pipeline/run_directory.h"
#include "pipeline/stages/stages.h"
#include "qa/run_report.h"

namespace ivorybill::pipeline {
namespace {

nlohmann::json read_json_if_present(const std::filesystem::path& p) {
  if (!std::filesystem::exists(p)) return nullptr;
  return nlohmann::json::parse(read_file(p));
}

// The histogram CSV that the run's hu_statistics stage wrote (bin_low_hu,bin_high_hu,voxels).
std::optional<qa::HistogramSeries> read_histogram(const std::filesystem::path& dir, const nlohmann::json& manifest) {
  for (const auto& s : manifest.value("config", nlohmann::json::object()).value("stages", nlohmann::json::array())) {
    if (s.value("stage", "") != "hu_statistics") continue;
    const std::string file = s["options"].value("histogram_file", "");
    // A manifest is a file like any other: its names are held to the rule outputs were written by.
    if (file.empty() || !output_file_problem(file).empty() || !lies_within(dir / file, dir) ||
        !std::filesystem::exists(dir / file))
      return std::nullopt;
    std::istringstream in(read_file(dir / file));
    std::string line;
    std::getline(in, line);  // header
    qa::HistogramSeries h;
    bool first = true;
    while (std::getline(in, line)) {
      int low = 0, high = 0;
      long long count = 0;
      if (std::sscanf(line.c_str(), "%d,%d,%lld", &low, &high, &count) != 3) continue;
      if (first) {
        h.first_hu = low;
        h.bin_width_hu = high - low;
        first = false;
      }
      h.counts.push_back(count);
    }
    if (!first) return h;
  }
  return std::nullopt;
}

}  // namespace

std::string render_report_from_run_dir(const std::filesystem::path& dir, const nlohmann::json& manifest,
                                       std::vector<std::string>* written) {
  const nlohmann::json metrics = read_json_if_present(dir / "metrics.json");
  qa::RunReportInput report;
  report.manifest = &manifest;
  if (!metrics.is_null()) report.metrics = &metrics;
  if (std::filesystem::exists(dir / "config.resolved.yaml"))
    report.resolved_yaml = read_file(dir / "config.resolved.yaml");
  report.histogram = read_histogram(dir, manifest);
  if (!metrics.is_null() && metrics.contains("thresholds")) {
    const auto& t = metrics["thresholds"];
    stages::Thresholds thresholds{t.value("air_tissue_hu", 0.0), t.value("tissue_bone_hu", 0.0),
                                  t["window"].value("level_hu", 0.0), t["window"].value("width_hu", 1.0)};
    report.histogram_marks = stages::histogram_marks(thresholds);
  }
  const nlohmann::json images = read_json_if_present(dir / "report/images.json");
  if (images.is_array())
    for (const auto& i : images)
      report.images.push_back(
          {i.value("file", ""), i.value("caption", ""), i.value("missing", ""), i.value("incomplete", false)});
  // Pictures other stages made (the rig's joints): listed in their metrics as "images": [{file, caption}].
  if (metrics.is_object())
    for (const auto& [stage, m] : metrics.items())
      if (m.is_object() && m.contains("images") && m["images"].is_array())
        for (const auto& i : m["images"])
          if (i.is_object() && std::filesystem::exists(dir / "report" / i.value("file", "")))
            report.images.push_back({i.value("file", ""), i.value("caption", ""), "", false});
  // The charts are drawn from the same manifest and metrics as the page, so the PNG files show what the
  // inline SVG shows.
  for (const auto& file : qa::write_report_charts(qa::report_charts(manifest, report.metrics), dir / "report"))
    if (written) written->push_back("report/" + file);
  report.chart_files = true;
  return qa::render_run_report(report);
}

void rebuild_report(const std::filesystem::path& dir) {
  const std::filesystem::path manifest_file = dir / kManifestFile;
  if (!std::filesystem::exists(manifest_file))
    throw IOError(
        fmt::format("{} has no {}: it is not a run directory, or its run did not finish", dir.string(), kManifestFile));
  // A run that is writing the directory holds its lock; the report waits for it to finish.
  const int fd = ::open((dir / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0 || ::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (fd >= 0) ::close(fd);
    throw IOError(
        fmt::format("run directory {} is in use by a run; rebuild its report when the run has finished", dir.string()));
  }
  try {
    nlohmann::json manifest;
    try {
      manifest = nlohmann::json::parse(read_file(manifest_file));
    } catch (const nlohmann::json::exception& e) {
      throw InvalidInputError(fmt::format("{}: not valid JSON ({})", manifest_file.string(), e.what()));
    }
    std::filesystem::create_directories(dir / "report");
    std::vector<std::string> files;
    write_file_atomic(dir / "report/index.html", render_report_from_run_dir(dir, manifest, &files));
    files.push_back("report/index.html");
    if (!manifest.contains("outputs") || !manifest["outputs"].is_array()) manifest["outputs"] = nlohmann::json::array();
    for (const auto& file : files) {
      nlohmann::json record = {
          {"path", file}, {"sha256", sha256_file(dir / file)}, {"bytes", std::filesystem::file_size(dir / file)}};
      bool found = false;
      for (auto& o : manifest["outputs"])
        if (o.value("path", "") == file) {
          o = record;
          found = true;
        }
      if (!found) manifest["outputs"].push_back(record);
    }
    write_file_atomic(manifest_file, manifest.dump(2) + "\n");
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}

}  // namespace ivorybill::pipeline
