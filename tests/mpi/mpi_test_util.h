// Running `asapp` under mpiexec from an ordinary test program. The launcher and its flags come
// from the environment the ctest properties set (ASAPP_MPIEXEC, ASAPP_MPIEXEC_PREFLAGS, OMPI_*),
// never from code. Every wait is bounded: a run that outlives its deadline is killed and reported.
#ifndef ASAPP_TESTS_MPI_MPI_TEST_UTIL_H_
#define ASAPP_TESTS_MPI_MPI_TEST_UTIL_H_

#include <sys/types.h>

#include <string>
#include <vector>

#include "testing/test_util.h"

namespace asapp::testing {

/// True when ASAPP_REQUIRE_MPI=1.
bool MpiRequired();
/// Empty when `mpiexec -n 1 asapp --version` works; else why not.
std::string MpiUnavailableReason();

/// Skips (or fails under ASAPP_REQUIRE_MPI=1) when MPI cannot launch.
#define ASAPP_MPI_OR_SKIP()                                                             \
  do {                                                                                  \
    const std::string why = ::asapp::testing::MpiUnavailableReason();                   \
    if (!why.empty()) {                                                                 \
      if (::asapp::testing::MpiRequired()) FAIL() << "ASAPP_REQUIRE_MPI=1 but " << why; \
      GTEST_SKIP() << "MPI not available: " << why;                                     \
    }                                                                                   \
  } while (0)

/// A launched `mpiexec -n ranks <preflags> asapp args...` with captured output.
struct MpiJob {
  pid_t pid = -1;
  std::string out_path, err_path;
};
MpiJob SpawnMpi(int ranks, const std::vector<std::string>& args);
/// Waits up to `deadline_s` (then kills the job's process group and reports exit 137).
CommandResult WaitMpi(const MpiJob& job, double deadline_s);
/// SpawnMpi + WaitMpi.
CommandResult RunMpi(int ranks, const std::vector<std::string>& args, double deadline_s = 120.0);

/// Processes below `root` (children, grandchildren, ...) whose command name is `name`, by pid.
std::vector<pid_t> DescendantsNamed(pid_t root, const std::string& name);

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_MPI_MPI_TEST_UTIL_H_
