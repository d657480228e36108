// gtest main for programs that mpiexec launches on several ranks: MPI is initialised at the
// transport's thread level, every rank runs every test, only rank 0 prints, and the exit code is
// the logical OR over ranks (MPI_Allreduce), so a failure on any rank fails the ctest test.
#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>
#include <string>

#include "transport/mpi/mpi_env.h"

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
  }
  const int mine = RUN_ALL_TESTS() != 0 ? 1 : 0;
  int any = 0;
  MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0 && any != 0 && mine == 0) std::cerr << "a test failed on another rank" << std::endl;
  asapp::mpi::FinalizeMpi();
  return any;
}
