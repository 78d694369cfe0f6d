// The built-in FEM solver against CalculiX (ccx) on the sample phantom's right-wing patagium: the model of
// tests/fem/patagium_fem_slow_test.cpp (the fold of the tucked scan meshed by TetGen, its attachments moved to
// the spread pose's true joint centres, 7 load steps of at most 15 degrees).
//
// Row 1: the first 3 load steps (ccx stops in the 4th to 6th, where the membrane buckles), solved REPEATS times
// by fem::solve_static and REPEATS times by `ccx -i job` on the CalculiX deck of the same model: the medians,
// their ratio, and the relative L2 difference of the displacements at the end of step 3. ccx's time is the
// whole program's run (reading the deck, writing its results); the built-in solver's is solve_static's.
// Row 2: the whole 7-step solve by the built-in solver (ccx does not get through it).
//
// Both run on one thread: the program restarts itself with OMP_NUM_THREADS=1 when the variable is not 1 (the
// OpenMP and BLAS libraries CHOLMOD uses read it when they are loaded, before main), and ccx inherits it.
//
//   build/bench/patagium_solve_bench [--repeats 3] [--json FILE]
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "displacement_difference.h"
#include "fem/calculix_deck.h"
#include "fem/calculix_results.h"
#include "fem/static_solver.h"
#include "patagium_sample.h"
#include "support/test_support.h"

namespace {

using namespace ivorybill;

constexpr int kComparedSteps = 3;

double seconds_of(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct SolveTotals {
  int increments = 0, iterations = 0, shifted = 0;
};

SolveTotals totals_of(const fem::StaticSolution& s) {
  SolveTotals t;
  for (const fem::StaticStepResult& step : s.steps) {
    t.increments += step.increments;
    t.iterations += step.iterations;
    t.shifted += step.shifted_iterations;
  }
  return t;
}

// Solves `model` `repeats` times; the seconds of each, the last solution kept.
std::vector<double> time_solves(const fem::FemModel& model, int repeats, fem::StaticSolution& last, const char* what) {
  std::vector<double> seconds;
  for (int r = 0; r < repeats; ++r) {
    seconds.push_back(seconds_of([&] { last = fem::solve_static(model); }));
    std::printf("  built-in, %s, run %d: %.2f s\n", what, r + 1, seconds.back());
    std::fflush(stdout);
  }
  return seconds;
}

int usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [--repeats N (1-100, default 3)] [--json FILE]\n", argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 3;
  std::string json_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeats" && i + 1 < argc) {
      char* end = nullptr;
      const long n = std::strtol(argv[++i], &end, 10);
      if (*end != '\0' || n < 1 || n > 100) return usage(argv[0]);
      repeats = static_cast<int>(n);
    } else if (a == "--json" && i + 1 < argc) {
      json_path = argv[++i];
    } else {
      return usage(argv[0]);
    }
  }
  const char* threads = std::getenv("OMP_NUM_THREADS");
  if (threads == nullptr || std::strcmp(threads, "1") != 0) {
    ::setenv("OMP_NUM_THREADS", "1", 1);
    ::execv("/proc/self/exe", argv);
    std::fprintf(stderr, "cannot restart with OMP_NUM_THREADS=1: %s\n", std::strerror(errno));
    return 1;
  }
  std::printf("patagium_solve_bench: %d repeats, OMP_NUM_THREADS=1 for the built-in solver and ccx\n", repeats);

  const auto t_build = std::chrono::steady_clock::now();
  const fem::testing::SamplePose tucked = fem::testing::make_sample_pose(phantom::Pose::tucked),
                                 spread = fem::testing::make_sample_pose(phantom::Pose::spread);
  const fem::testing::SampleWingModel wing = fem::testing::sample_right_wing_model(tucked, spread);
  const fem::FemModel& full = wing.model.model;
  const double model_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_build).count();
  std::printf(
      "model: %zu tetrahedra, %zu nodes, %zu load steps, largest bone rotation %.1f deg (phantoms, fold, "
      "mesh and model in %.1f s)\n",
      full.tets.size(), full.nodes.size(), full.steps.size(), wing.model.max_rotation_deg, model_s);
  if (static_cast<int>(full.steps.size()) < kComparedSteps) {
    std::fprintf(stderr, "the model has %zu load steps, fewer than the %d compared\n", full.steps.size(),
                 kComparedSteps);
    return 1;
  }
  fem::FemModel first = full;
  first.steps.resize(kComparedSteps);

  nlohmann::json out = {{"benchmark", "patagium_solve_bench"},
                        {"repeats", repeats},
                        {"omp_num_threads", 1},
                        {"model",
                         {{"tetrahedra", full.tets.size()},
                          {"nodes", full.nodes.size()},
                          {"load_steps", full.steps.size()},
                          {"max_rotation_deg", wing.model.max_rotation_deg}}}};

  // Row 1: the first 3 steps, built-in against ccx.
  fem::StaticSolution ours;
  const std::vector<double> ours_s = time_solves(first, repeats, ours, "3 steps");
  const SolveTotals ours_totals = totals_of(ours);
  nlohmann::json row1 = {{"steps", kComparedSteps},
                         {"builtin_seconds", ours_s},
                         {"builtin_median_s", median(ours_s)},
                         {"builtin_increments", ours_totals.increments},
                         {"builtin_iterations", ours_totals.iterations}};
  std::string ccx_line;
  if (ivorybill::testing::run_command("command -v ccx").exit_code != 0) {
    ccx_line = "ccx (CalculiX, Debian package calculix-ccx) is not on PATH: its runs are skipped";
    std::printf("%s\n", ccx_line.c_str());
    row1["ccx"] = nullptr;
    row1["ccx_skipped"] = ccx_line;
  } else {
    ivorybill::testing::ScratchDir dir;
    ivorybill::testing::write_text(dir / "job.inp", fem::calculix_deck(first));
    std::vector<double> ccx_s;
    ivorybill::testing::CommandResult run;
    for (int r = 0; r < repeats && run.exit_code <= 0; ++r) {
      ccx_s.push_back(seconds_of([&] {
        run = ivorybill::testing::run_command("cd '" + dir.path().string() + "' && OMP_NUM_THREADS=1 ccx -i job");
      }));
      std::printf("  ccx, 3 steps, run %d: %.2f s (exit status %d)\n", r + 1, ccx_s.back(), run.exit_code);
      std::fflush(stdout);
    }
    if (run.exit_code != 0) {
      const std::string tail = run.output.size() > 2000 ? run.output.substr(run.output.size() - 2000) : run.output;
      std::printf("ccx failed (exit status %d):\n%s\n", run.exit_code, tail.c_str());
      row1["ccx_error"] = tail;
    } else {
      const fem::CalculixResults ccx = fem::parse_calculix_dat(read_file(dir / "job.dat"), "job.dat");
      const fem::CalculixFrame& theirs = ccx.end_of_step(kComparedSteps);
      const double rel_l2 =
          fem::testing::relative_l2_difference(ours.steps.back().displacement_mm, theirs.displacement_mm);
      row1["ccx_seconds"] = ccx_s;
      row1["ccx_median_s"] = median(ccx_s);
      row1["ratio_builtin_over_ccx"] = median(ours_s) / median(ccx_s);
      row1["relative_l2_displacement_difference"] = rel_l2;
      std::printf(
          "row 1, the first %d steps: built-in median %.2f s (%d increments, %d iterations), ccx median %.2f s, "
          "ratio built-in / ccx %.2f; relative L2 displacement difference at the end of step %d: %.2e\n",
          kComparedSteps, median(ours_s), ours_totals.increments, ours_totals.iterations, median(ccx_s),
          median(ours_s) / median(ccx_s), kComparedSteps, rel_l2);
    }
  }
  out["first_steps"] = row1;

  // Row 2: all load steps, built-in only.
  fem::StaticSolution whole;
  const std::vector<double> whole_s = time_solves(full, repeats, whole, "all steps");
  const SolveTotals whole_totals = totals_of(whole);
  out["all_steps"] = {{"steps", full.steps.size()},
                      {"builtin_seconds", whole_s},
                      {"builtin_median_s", median(whole_s)},
                      {"builtin_increments", whole_totals.increments},
                      {"builtin_iterations", whole_totals.iterations},
                      {"builtin_shifted_iterations", whole_totals.shifted},
                      {"ccx", "not comparable: ccx stops in step 4 to 6, where the membrane buckles"}};
  std::printf(
      "row 2, all %zu steps: built-in median %.2f s (%d increments, %d iterations, %d with a shifted tangent); "
      "ccx not comparable\n",
      full.steps.size(), median(whole_s), whole_totals.increments, whole_totals.iterations, whole_totals.shifted);

  if (!json_path.empty()) {
    std::ofstream f(json_path);
    f << out.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", json_path.c_str());
      return 1;
    }
    std::printf("wrote %s\n", json_path.c_str());
  }
  return 0;
}
