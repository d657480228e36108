/// \file
/// The MPI process environment of the mpi transport: initialisation at the thread level the
/// transport needs, and the lock that serialises MPI calls when the library gives less than
/// MPI_THREAD_MULTIPLE.
///
/// Threads that call MPI: the robot's loop, the progress thread (mpi_progress.h) and, on rank 0,
/// the trace sampler. With MPI_THREAD_MULTIPLE (Open MPI with osc sm or ucx) they call MPI freely;
/// with MPI_THREAD_SERIALIZED (e.g. Open MPI's osc pt2pt) every MPI call goes through MpiCallLock,
/// which then holds one process-wide mutex. Below SERIALIZED the transport refuses to start.
#ifndef ASAPP_TRANSPORT_MPI_MPI_ENV_H_
#define ASAPP_TRANSPORT_MPI_MPI_ENV_H_

#include <mpi.h>

#include <mutex>
#include <string>

namespace asapp::mpi {

/// MPI_THREAD_MULTIPLE, or MPI_THREAD_SERIALIZED when the environment says
/// ASAPP_MPI_THREAD_LEVEL=serialized (Open MPI's osc pt2pt refuses windows under MULTIPLE).
int RequestedThreadLevel();

/// MPI_Init_thread at RequestedThreadLevel() (a no-op when MPI is initialised already).
/// False with a message when the library provides less than MPI_THREAD_SERIALIZED.
bool InitMpi(int* argc, char*** argv, std::string* error);

/// MPI_Finalize unless finalised already.
void FinalizeMpi();

/// The thread level MPI provided (after InitMpi or MPI_Init_thread elsewhere).
int ProvidedThreadLevel();

/// "MPI_THREAD_MULTIPLE" etc.
std::string ThreadLevelName(int level);

/// Scoped: locks the process-wide MPI mutex unless the library is MPI_THREAD_MULTIPLE.
class MpiCallLock {
 public:
  MpiCallLock();
  ~MpiCallLock();
  MpiCallLock(const MpiCallLock&) = delete;
  MpiCallLock& operator=(const MpiCallLock&) = delete;

 private:
  bool locked_ = false;
};

/// Collective: true on every rank when `ok` holds on every rank; otherwise every rank's `message`
/// becomes the first failing rank's message (prefixed by its rank). For start-up checks, so that
/// no rank is left waiting in a collective the failing one never reaches.
bool AllOk(MPI_Comm comm, bool ok, std::string* message);

/// Throws std::runtime_error naming `what` when `code` is not MPI_SUCCESS.
void CheckMpi(int code, const char* what);

}  // namespace asapp::mpi

#endif  // ASAPP_TRANSPORT_MPI_MPI_ENV_H_
