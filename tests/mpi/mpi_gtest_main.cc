// gtest main for programs that mpiexec launches on several ranks: MPI is initialised at the
// transport's thread level, every rank runs every test, only rank 0 prints the run (the other
// ranks print just their failed assertions, prefixed by their rank), and the exit code is the
// logical OR over ranks (MPI_Allreduce), so a failure on any rank fails the ctest test.
#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>
#include <string>

#include "transport/mpi/mpi_env.h"

namespace {

/// On ranks other than 0: each failed assertion, with the rank and the test it failed in.
/// (The test's name is kept from OnTestStart: gtest holds its lock while it reports a result.)
class FailurePrinter : public ::testing::EmptyTestEventListener {
 public:
  explicit FailurePrinter(int rank) : rank_(rank) {}
  void OnTestStart(const ::testing::TestInfo& test) override {
    test_ = std::string(test.test_suite_name()) + "." + test.name();
  }
  void OnTestPartResult(const ::testing::TestPartResult& result) override {
    if (!result.failed()) return;
    std::cerr << "[rank " << rank_ << "] " << test_ << " " << (result.file_name() ? result.file_name() : "?") << ":"
              << result.line_number() << ": " << result.message() << std::endl;
  }

 private:
  int rank_;
  std::string test_;
};

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  std::string error;
  if (!asapp::mpi::InitMpi(&argc, &argv, &error)) {
    std::cerr << "MPI unavailable: " << error << std::endl;
    const char* require = std::getenv("ASAPP_REQUIRE_MPI");
    return require != nullptr && std::string(require) == "1" ? 1 : 0;
  }
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
    listeners.Append(new FailurePrinter(rank));
  }
  const int mine = RUN_ALL_TESTS() != 0 ? 1 : 0;
  int any = 0;
  MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0 && any != 0 && mine == 0) std::cerr << "a test failed on another rank" << std::endl;
  asapp::mpi::FinalizeMpi();
  return any;
}
