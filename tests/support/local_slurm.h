// A private one-node Slurm for tests (scripts/slurm_local.sh in a scratch folder): started by the
// constructor, stopped (and SLURM_CONF restored) by the destructor whatever the test did. Tests that use it
// carry the CTest resource lock "slurm", so two clusters never run at once. Header-only: include it only in
// test executables that link ivorybill_pipeline (for the subprocess helper).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "pipeline/subprocess.h"
#include "support/test_support.h"

namespace ivorybill::testing {

// Why this machine cannot run the local Slurm, or empty when it can.
inline std::string missing_slurm_prerequisite() {
  if (::geteuid() != 0) return "not root: slurm_local.sh starts munged, slurmctld and slurmd as root";
  for (const char* p : {"munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scancel"}) {
    if (!find_executable(p) && !find_executable(std::string("/usr/sbin/") + p))
      return std::string(p) + " not installed (Debian packages slurm-wlm and munge: scripts/install_deps.sh)";
  }
  return {};
}

// Starts the cluster; stops it (and restores SLURM_CONF) when it goes out of scope, whatever the test did.
class LocalSlurm {
 public:
  explicit LocalSlurm(std::filesystem::path state_dir) : state_dir_(std::move(state_dir)) {
    port_ = 17000 + 2 * static_cast<int>(::getpid() % 4000);
    const char* old = std::getenv("SLURM_CONF");
    if (old) old_conf_ = old;
    const auto t0 = std::chrono::steady_clock::now();
    start_ = script("start", 120);
    start_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (start_.ok()) ::setenv("SLURM_CONF", (state_dir_ / "slurm.conf").c_str(), 1);
  }
  ~LocalSlurm() {
    stop();
    if (old_conf_)
      ::setenv("SLURM_CONF", old_conf_->c_str(), 1);
    else
      ::unsetenv("SLURM_CONF");
  }
  SubprocessResult start_again() { return script("start", 120); }
  SubprocessResult stop() { return script("stop", 60); }
  SubprocessResult status() { return script("status", 30); }
  const SubprocessResult& start_result() const { return start_; }
  double start_seconds() const { return start_seconds_; }

 private:
  SubprocessResult script(const std::string& action, double timeout) {
    SubprocessOptions o;
    o.argv = {"/bin/bash", (source_dir() / "scripts/slurm_local.sh").string(), action, state_dir_.string()};
    o.environment = {{"IVORYBILL_SLURM_PORT", std::to_string(port_)}};
    o.timeout_seconds = timeout;
    return run_subprocess(o);
  }
  std::filesystem::path state_dir_;
  int port_ = 0;
  std::optional<std::string> old_conf_;
  SubprocessResult start_;
  double start_seconds_ = 0;
};

}  // namespace ivorybill::testing
