#include "transport/mpi/mpi_env.h"

#include <atomic>
#include <cstdlib>
#include <stdexcept>

namespace asapp::mpi {
namespace {

std::mutex& CallMutex() {
  static std::mutex m;
  return m;
}

std::atomic<int> g_level{-1};

int QueryLevel() {
  int level = g_level.load(std::memory_order_relaxed);
  if (level >= 0) return level;
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) return MPI_THREAD_SINGLE;
  MPI_Query_thread(&level);
  g_level.store(level, std::memory_order_relaxed);
  return level;
}

}  // namespace

int RequestedThreadLevel() {
  const char* v = std::getenv("ASAPP_MPI_THREAD_LEVEL");
  return v != nullptr && std::string(v) == "serialized" ? MPI_THREAD_SERIALIZED : MPI_THREAD_MULTIPLE;
}

std::string ThreadLevelName(int level) {
  if (level == MPI_THREAD_MULTIPLE) return "MPI_THREAD_MULTIPLE";
  if (level == MPI_THREAD_SERIALIZED) return "MPI_THREAD_SERIALIZED";
  if (level == MPI_THREAD_FUNNELED) return "MPI_THREAD_FUNNELED";
  return "MPI_THREAD_SINGLE";
}

bool InitMpi(int* argc, char*** argv, std::string* error) {
  int initialized = 0;
  MPI_Initialized(&initialized);
  int provided = MPI_THREAD_SINGLE;
  if (initialized) {
    MPI_Query_thread(&provided);
  } else if (MPI_Init_thread(argc, argv, RequestedThreadLevel(), &provided) != MPI_SUCCESS) {
    if (error) *error = "MPI_Init_thread failed";
    return false;
  }
  g_level.store(provided);
  if (provided < MPI_THREAD_SERIALIZED) {
    if (error)
      *error = "the MPI library provides only " + ThreadLevelName(provided) +
               "; the mpi transport needs MPI_THREAD_SERIALIZED or MPI_THREAD_MULTIPLE (a progress thread)";
    return false;
  }
  return true;
}

void FinalizeMpi() {
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (initialized && !finalized) MPI_Finalize();
}

int ProvidedThreadLevel() { return QueryLevel(); }

MpiCallLock::MpiCallLock() {
  if (QueryLevel() != MPI_THREAD_MULTIPLE) {
    CallMutex().lock();
    locked_ = true;
  }
}

MpiCallLock::~MpiCallLock() {
  if (locked_) CallMutex().unlock();
}

bool AllOk(MPI_Comm comm, bool ok, std::string* message) {
  MpiCallLock lock;
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const int mine = ok ? size : rank;
  int first = size;
  if (MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm) != MPI_SUCCESS) {
    *message = "MPI_Allreduce (start-up check) failed";
    return false;
  }
  if (first == size) return true;
  int length = rank == first ? static_cast<int>(message->size()) : 0;
  MPI_Bcast(&length, 1, MPI_INT, first, comm);
  std::string text(static_cast<std::size_t>(length), ' ');
  if (rank == first) text = *message;
  if (length > 0) MPI_Bcast(text.data(), length, MPI_CHAR, first, comm);
  *message = size > 1 ? "rank " + std::to_string(first) + ": " + text : text;
  return false;
}

void CheckMpi(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw std::runtime_error(std::string(what) + " failed: " + std::string(text, static_cast<std::size_t>(length)));
}

}  // namespace asapp::mpi
