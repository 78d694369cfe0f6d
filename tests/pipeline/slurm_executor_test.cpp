// The Slurm executor without a Slurm: script text (run through bash), chunking, and error handling with
// fake sbatch/squeue/scancel/scontrol scripts placed first on PATH. The real cluster is exercised in
// slurm_cluster_slow_test.cpp.
#include "pipeline/slurm_executor.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "pipeline/subprocess.h"
#include "support/test_support.h"

namespace ivorybill {
namespace {

using ::testing::HasSubstr;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A folder of fake Slurm commands, put first on PATH (or alone on it) for the object's lifetime.
class FakeSlurm {
 public:
  explicit FakeSlurm(bool keep_system_path = true) {
    const char* old = std::getenv("PATH");
    had_path_ = old != nullptr;
    old_path_ = old ? old : "";
    const std::string path = keep_system_path ? dir_.path().string() + ":/usr/bin:/bin" : dir_.path().string();
    ::setenv("PATH", path.c_str(), 1);
  }
  ~FakeSlurm() {
    if (had_path_)
      ::setenv("PATH", old_path_.c_str(), 1);
    else
      ::unsetenv("PATH");
  }
  // Writes an executable /bin/sh script named `name` with the given body.
  void command(const std::string& name, const std::string& body) {
    const auto p = dir_ / name;
    testing::write_text(p, "#!/bin/sh\n" + body + "\n");
    ::chmod(p.c_str(), 0755);
  }
  std::filesystem::path path() const { return dir_.path(); }

 private:
  testing::ScratchDir dir_;
  std::string old_path_;
  bool had_path_ = false;
};

SlurmArrayRequest request(const std::filesystem::path& work_dir) {
  SlurmArrayRequest r;
  r.job_name = "sweep-test";
  r.task_count = 6;
  r.task_command = {"/bin/echo", "{index}"};
  r.work_dir = work_dir;
  r.max_array_size = 1001;  // no scontrol call
  r.command_timeout_seconds = 10;
  return r;
}

TEST(SlurmExecutor, ChunksRespectMaxArraySizeWithCorrectOffsets) {
  using Chunks = std::vector<std::pair<std::size_t, std::size_t>>;
  EXPECT_EQ(slurm_array_chunks(2500, 1001), (Chunks{{0, 1000}, {1001, 2001}, {2002, 2499}}));
  EXPECT_EQ(slurm_array_chunks(1001, 1001), (Chunks{{0, 1000}}));
  EXPECT_EQ(slurm_array_chunks(1002, 1001), (Chunks{{0, 1000}, {1001, 1001}}));
  EXPECT_EQ(slurm_array_chunks(6, 1001), (Chunks{{0, 5}}));
  EXPECT_EQ(slurm_array_chunks(3, 1), (Chunks{{0, 0}, {1, 1}, {2, 2}}));
  EXPECT_THROW(slurm_array_chunks(3, 0), ConfigError);
}

TEST(SlurmExecutor, ScriptHasTheSbatchLinesAndArraySpecWithThrottle) {
  testing::ScratchDir dir;
  auto r = request(dir.path());
  r.task_count = 2500;
  r.throttle = 4;
  r.partition = "debug";
  r.time_limit = "00:30:00";
  r.mem_mb = 2048;
  r.cpus_per_task = 2;
  const std::string s = slurm_job_script(r, 1001, 2001);
  const std::string logs = (std::filesystem::absolute(dir.path()) / "slurm").lexically_normal().string();
  EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
  EXPECT_THAT(s, HasSubstr("#SBATCH --job-name=sweep-test\n"));
  EXPECT_THAT(s, HasSubstr("#SBATCH --array=0-1000%4\n"));
  EXPECT_THAT(s, HasSubstr("#SBATCH --output=" + logs + "/%A_%a.out\n"));
  EXPECT_THAT(s, HasSubstr("#SBATCH --error=" + logs + "/%A_%a.err\n"));
  EXPECT_THAT(s, HasSubstr("#SBATCH --partition=debug\n"));
  EXPECT_THAT(s, HasSubstr("#SBATCH --time=00:30:00\n"));
  EXPECT_THAT(s, HasSubstr("#SBATCH --mem=2048M\n"));
  EXPECT_THAT(s, HasSubstr("#SBATCH --cpus-per-task=2\n"));
  EXPECT_THAT(s, HasSubstr("\nset -eu\n"));
  EXPECT_THAT(s, HasSubstr("IVORYBILL_TASK_OFFSET=1001\n"));
  // The #SBATCH block comes before the first command (sbatch stops reading them there).
  EXPECT_LT(s.rfind("#SBATCH"), s.find("set -eu"));

  r.throttle = 0;
  r.partition.clear();
  r.mem_mb = 0;
  const std::string plain = slurm_job_script(r, 2002, 2499);
  EXPECT_THAT(plain, HasSubstr("#SBATCH --array=0-497\n"));
  EXPECT_THAT(plain, ::testing::Not(HasSubstr("--partition")));
  EXPECT_THAT(plain, ::testing::Not(HasSubstr("--mem")));
  EXPECT_THROW(slurm_job_script(r, 2002, 2500), ConfigError);
}

TEST(SlurmExecutor, ScriptQuotesEveryArgumentAndExpandsTheGlobalIndex) {
  // Run the script body with bash as Slurm would (task 3 of the chunk starting at 1001): printf shows
  // exactly the arguments the command receives.
  testing::ScratchDir dir;
  auto r = request(dir.path());
  r.task_count = 2500;
  r.task_command = {"printf",         "[%s]\\n",   "a b",     "it's",           "\"dq\"",
                    "$HOME `id` ;|&", "x{index}y", "{index}", "{index}{index}", ""};
  r.environment = {{"IVB_VALUE", "v with 'quotes' and $x"}};
  const std::string script = slurm_job_script(r, 1001, 2001);
  const auto path = dir / "job.sh";
  testing::write_text(path, script + "\n");
  SubprocessOptions o;
  o.argv = {"/bin/bash", path.string()};
  o.environment = {{"SLURM_ARRAY_TASK_ID", "3"}};
  auto result = run_subprocess(o);
  ASSERT_TRUE(result.ok()) << result.stderr_text << "\n" << script;
  EXPECT_EQ(result.stdout_text, "[a b]\n[it's]\n[\"dq\"]\n[$HOME `id` ;|&]\n[x1004y]\n[1004]\n[10041004]\n[]\n");

  r.task_command = {"/bin/sh", "-c", "printf '%s|%s' \"$IVB_VALUE\" \"$IVORYBILL_TASK_INDEX\""};
  testing::write_text(path, slurm_job_script(r, 0, 1000));
  o.environment = {{"SLURM_ARRAY_TASK_ID", "7"}};
  result = run_subprocess(o);
  ASSERT_TRUE(result.ok()) << result.stderr_text;
  EXPECT_EQ(result.stdout_text, "v with 'quotes' and $x|7");

  // Outside Slurm (no SLURM_ARRAY_TASK_ID) the script stops instead of running task "0".
  o.environment.clear();
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  EXPECT_FALSE(run_subprocess(o).ok());
}

TEST(SlurmExecutor, InvalidRequestsAreConfigErrorsNamingTheField) {
  testing::ScratchDir dir;
  auto expect_error = [&](SlurmArrayRequest r, const std::string& field) {
    try {
      validate(r);
      FAIL() << "accepted bad " << field;
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr(field));
    }
  };
  auto r = request(dir.path());
  EXPECT_NO_THROW(validate(r));
  auto bad = r;
  bad.job_name = "two words";
  expect_error(bad, "job_name");
  bad = r;
  bad.task_count = 0;
  expect_error(bad, "task_count");
  bad = r;
  bad.task_command.clear();
  expect_error(bad, "task_command");
  bad = r;
  bad.partition = "a;b";
  expect_error(bad, "partition");
  bad = r;
  bad.time_limit = "1h";
  expect_error(bad, "time_limit");
  bad = r;
  bad.cpus_per_task = 0;
  expect_error(bad, "cpus_per_task");
  bad = r;
  bad.throttle = -1;
  expect_error(bad, "throttle");
  bad = r;
  bad.environment = {{"1BAD", "x"}};
  expect_error(bad, "environment");
  bad = r;
  bad.work_dir = dir / "100%";
  expect_error(bad, "work_dir");
}

TEST(SlurmExecutor, SbatchMissingSaysSoAndPointsToTheLocalExecutor) {
  testing::ScratchDir work;
  FakeSlurm fake(/*keep_system_path=*/false);  // PATH holds only an empty folder
  try {
    submit_slurm_array(request(work.path()));
    FAIL() << "no exception";
  } catch (const ResourceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("sbatch not found on PATH"));
    EXPECT_THAT(e.what(), HasSubstr("--executor local"));
  }
}

TEST(SlurmExecutor, SbatchRejectionQuotesItsStderr) {
  testing::ScratchDir work;
  FakeSlurm fake;
  fake.command("sbatch",
               "echo 'sbatch: error: Batch job submission failed: invalid partition specified: nope' >&2\nexit 1");
  auto r = request(work.path());
  r.partition = "nope";
  try {
    submit_slurm_array(r);
    FAIL() << "no exception";
  } catch (const ResourceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("invalid partition specified: nope"));
    EXPECT_THAT(e.what(), HasSubstr("sbatch rejected"));
    EXPECT_THAT(e.what(), HasSubstr("exit status 1"));
  }
  // The script was written before the submission, for the user to inspect.
  EXPECT_TRUE(std::filesystem::exists(work / "slurm/sweep-test-0.sh"));
}

TEST(SlurmExecutor, GarbageFromSbatchIsNotTakenForAJobId) {
  testing::ScratchDir work;
  FakeSlurm fake;
  fake.command("sbatch", "echo 'Submitted batch job'");
  try {
    submit_slurm_array(request(work.path()));
    FAIL() << "no exception";
  } catch (const ResourceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("printed no job id"));
    EXPECT_THAT(e.what(), HasSubstr("Submitted batch job"));
  }
}

TEST(SlurmExecutor, HangingSbatchTimesOut) {
  testing::ScratchDir work;
  FakeSlurm fake;
  fake.command("sbatch", "sleep 30");
  auto r = request(work.path());
  r.command_timeout_seconds = 0.3;
  try {
    submit_slurm_array(r);
    FAIL() << "no exception";
  } catch (const ResourceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("timed out"));
  }
}

TEST(SlurmExecutor, LargeRequestIsSplitIntoChainedArraysWhenThrottled) {
  testing::ScratchDir work;
  FakeSlurm fake;
  // Records its arguments and prints ids 101, 102, ... as --parsable does (with a cluster name).
  const auto log = fake.path() / "sbatch.log";
  const auto counter = fake.path() / "n";
  fake.command("sbatch", "n=$(cat '" + counter.string() + "' 2>/dev/null || echo 100); n=$((n + 1)); echo $n > '" +
                             counter.string() + "'; echo \"$@\" >> '" + log.string() + "'; echo \"$n;ivorybill\"");
  auto r = request(work.path());
  r.task_count = 2500;
  r.throttle = 2;
  const SlurmSubmission s = submit_slurm_array(r);
  EXPECT_EQ(s.job_ids, (std::vector<std::string>{"101", "102", "103"}));
  using Chunks = std::vector<std::pair<std::size_t, std::size_t>>;
  EXPECT_EQ(s.ranges, (Chunks{{0, 1000}, {1001, 2001}, {2002, 2499}}));
  ASSERT_EQ(s.scripts.size(), 3u);
  const std::string calls = slurp(log);
  EXPECT_THAT(calls, HasSubstr("--parsable " + s.scripts[0].string() + "\n"));
  EXPECT_THAT(calls, HasSubstr("--parsable --dependency=afterany:101 " + s.scripts[1].string() + "\n"));
  EXPECT_THAT(calls, HasSubstr("--parsable --dependency=afterany:102 " + s.scripts[2].string() + "\n"));
  EXPECT_THAT(slurp(s.scripts[1]), HasSubstr("#SBATCH --array=0-1000%2\n"));
  EXPECT_THAT(slurp(s.scripts[1]), HasSubstr("IVORYBILL_TASK_OFFSET=1001\n"));
  EXPECT_THAT(slurp(s.scripts[2]), HasSubstr("#SBATCH --array=0-497%2\n"));
  EXPECT_THAT(slurp(s.scripts[2]), HasSubstr("IVORYBILL_TASK_OFFSET=2002\n"));

  // Without a throttle the chunks are independent.
  std::filesystem::remove(log);
  r.throttle = 0;
  submit_slurm_array(r);
  EXPECT_THAT(slurp(log), ::testing::Not(HasSubstr("--dependency")));
}

TEST(SlurmExecutor, FailureOfALaterChunkCancelsTheEarlierOnes) {
  testing::ScratchDir work;
  FakeSlurm fake;
  const auto counter = fake.path() / "n";
  const auto cancelled = fake.path() / "scancel.log";
  fake.command("sbatch", "if [ -e '" + counter.string() +
                             "' ]; then echo 'sbatch: error: QOSMaxSubmitJobPerUserLimit' >&2; exit 1; fi\ntouch '" +
                             counter.string() + "'; echo 77");
  fake.command("scancel", "echo \"$@\" >> '" + cancelled.string() + "'");
  auto r = request(work.path());
  r.task_count = 1500;
  try {
    submit_slurm_array(r);
    FAIL() << "no exception";
  } catch (const ResourceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("QOSMaxSubmitJobPerUserLimit"));
    EXPECT_THAT(e.what(), HasSubstr("chunk 2 of 2"));
    EXPECT_THAT(e.what(), HasSubstr("were cancelled"));
  }
  EXPECT_EQ(slurp(cancelled), "77\n");
}

TEST(SlurmExecutor, MaxArraySizeIsReadFromScontrol) {
  FakeSlurm fake;
  fake.command("scontrol", "echo 'MaxArraySize            = 40001'\necho 'MaxJobCount             = 10000'");
  EXPECT_EQ(slurm_max_array_size(5), 40001u);
  fake.command("scontrol", "echo 'slurm_load_ctl_conf error: Unable to contact slurm controller' >&2; exit 1");
  EXPECT_EQ(slurm_max_array_size(5), 1001u);
  fake.command("scontrol", "echo 'MaxArraySize = lots'");
  EXPECT_EQ(slurm_max_array_size(5), 1001u);
}

TEST(SlurmExecutor, MaxArraySizeFromScontrolDrivesTheChunks) {
  testing::ScratchDir work;
  FakeSlurm fake;
  fake.command("scontrol", "echo 'MaxArraySize            = 4'");
  fake.command("sbatch", "echo 9");
  auto r = request(work.path());
  r.max_array_size = 0;  // ask scontrol
  r.task_count = 10;
  const SlurmSubmission s = submit_slurm_array(r);
  using Chunks = std::vector<std::pair<std::size_t, std::size_t>>;
  EXPECT_EQ(s.ranges, (Chunks{{0, 3}, {4, 7}, {8, 9}}));
}

TEST(SlurmExecutor, WaitCountsDoneAndFailedTasksAsSqueueReportsThem) {
  FakeSlurm fake;
  const auto counter = fake.path() / "polls";
  // First poll: one running, one pending; then both finished, one of them failed.
  fake.command("squeue", "n=$(cat '" + counter.string() + "' 2>/dev/null || echo 0); echo $((n + 1)) > '" +
                             counter.string() +
                             "'\nif [ $n -eq 0 ]; then printf '5_0|RUNNING\\n5_1|PENDING\\n'; "
                             "else printf '5_0|COMPLETED\\n5_1|FAILED\\n'; fi");
  SlurmSubmission s{{"5"}, {{0, 1}}, {}};
  std::vector<std::string> reports;
  auto result = wait_for_slurm_jobs(s, 0.01, [&](std::string_view task, double) {
    reports.emplace_back(task);
    return true;
  });
  EXPECT_EQ(result.done, 1u);
  EXPECT_EQ(result.failed, 1u);
  EXPECT_EQ(result.unknown, 0u);
  using Failed = std::vector<std::pair<std::size_t, std::string>>;
  EXPECT_EQ(result.failed_tasks, (Failed{{1, "FAILED"}}));
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_EQ(reports[0], "slurm: 0 done, 0 failed, 1 running, 1 pending of 2");
  EXPECT_EQ(reports[1], "slurm: 1 done, 1 failed, 0 running, 0 pending of 2");
}

TEST(SlurmExecutor, ActiveJobsAreThoseWithATaskPendingOrRunning) {
  FakeSlurm fake;
  fake.command("squeue", "printf '5_0|COMPLETED\\n6_1|RUNNING\\n6_2|COMPLETED\\n7_0|PENDING\\n8_0|FAILED\\n'");
  EXPECT_EQ(active_slurm_jobs({"5", "6", "7", "8"}), (std::vector<std::string>{"6", "7"}));
  EXPECT_TRUE(active_slurm_jobs({}).empty());
  fake.command("squeue", "echo 'slurm_load_jobs error: Unable to contact slurm controller' >&2; exit 1");
  try {
    active_slurm_jobs({"5"});
    FAIL() << "no error";
  } catch (const ResourceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot tell whether jobs 5 still run"));
    EXPECT_THAT(e.what(), HasSubstr("Unable to contact"));
  }
}

TEST(SlurmExecutor, SubmissionsRoundTripThroughJsonAndBadOnesAreNamed) {
  const SlurmSubmission s{{"5", "6"}, {{0, 999}, {1000, 1499}}, {}};
  const SlurmSubmission back = slurm_submission_from_json(slurm_submission_to_json(s), "jobs.json");
  EXPECT_EQ(back.job_ids, s.job_ids);
  EXPECT_EQ(back.ranges, s.ranges);
  for (const char* bad : {R"({"job_ids": ["5"]})", R"({"job_ids": ["5x"], "ranges": [[0, 1]]})",
                          R"({"job_ids": ["5", "6"], "ranges": [[0, 1]]})"}) {
    try {
      slurm_submission_from_json(nlohmann::json::parse(bad), "out/slurm/jobs.json");
      FAIL() << bad;
    } catch (const IOError& e) {
      EXPECT_THAT(e.what(), HasSubstr("out/slurm/jobs.json")) << bad;
    }
  }
}

TEST(SlurmExecutor, FailedTasksAreNamedByTheirGlobalIndex) {
  FakeSlurm fake;
  fake.command("squeue", "printf '5_3|COMPLETED\\n6_2|TIMEOUT\\n6_0|OUT_OF_MEMORY\\n5_1|CANCELLED by 0\\n'");
  SlurmSubmission s{{"5", "6"}, {{0, 999}, {1000, 1499}}, {}};
  auto result = wait_for_slurm_jobs(s, 0.01, {});
  EXPECT_EQ(result.done, 1u);
  EXPECT_EQ(result.failed, 3u);
  EXPECT_EQ(result.unknown, 1496u);
  using Failed = std::vector<std::pair<std::size_t, std::string>>;
  EXPECT_EQ(result.failed_tasks, (Failed{{1, "CANCELLED"}, {1000, "OUT_OF_MEMORY"}, {1002, "TIMEOUT"}}));
}

TEST(SlurmExecutor, WaitTreatsAPurgedJobAsFinished) {
  FakeSlurm fake;
  fake.command("squeue", "echo 'slurm_load_jobs error: Invalid job id specified' >&2; exit 1");
  SlurmSubmission s{{"5"}, {{0, 2}}, {}};
  auto result = wait_for_slurm_jobs(s, 0.01, {});
  EXPECT_EQ(result.done, 0u);
  EXPECT_EQ(result.unknown, 3u);
}

TEST(SlurmExecutor, WaitGivesUpWhenSqueueFailsRepeatedly) {
  FakeSlurm fake;
  fake.command("squeue", "echo 'squeue: error: Unable to contact slurm controller (connect failure)' >&2; exit 1");
  SlurmSubmission s{{"5"}, {{0, 0}}, {}};
  try {
    wait_for_slurm_jobs(s, 0.01, {});
    FAIL() << "no exception";
  } catch (const ResourceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("5 times in a row"));
    EXPECT_THAT(e.what(), HasSubstr("Unable to contact slurm controller"));
  }
}

TEST(SlurmExecutor, CancellingTheWaitCancelsTheJobs) {
  FakeSlurm fake;
  const auto cancelled = fake.path() / "scancel.log";
  fake.command("squeue", "printf '8_0|RUNNING\\n9_0|PENDING\\n'");
  fake.command("scancel", "echo \"$@\" >> '" + cancelled.string() + "'");
  SlurmSubmission s{{"8", "9"}, {{0, 0}, {1, 1}}, {}};
  int calls = 0;
  EXPECT_THROW(wait_for_slurm_jobs(s, 0.01, [&](std::string_view, double) { return ++calls < 3; }), CancelledError);
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(slurp(cancelled), "8 9\n");
}

}  // namespace
}  // namespace ivorybill
