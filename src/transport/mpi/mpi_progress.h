/// \file
/// MpiProgressThread: keeps this rank's RMA target progressing while its robot computes.
///
/// Across hosts (osc pt2pt / ucx over TCP) and with MPICH even on one host, nobody serves a Get
/// of this rank's window until the rank next enters MPI (docs/DESIGN.md "MPI across hosts"), so a
/// long local update would stall every reader. The thread enters MPI every `period` seconds
/// (MPI_Iprobe on a private duplicate of the communicator, which runs the progress engine) and
/// measures its own CPU time. With osc sm on one host a Get never needs the owner; the thread
/// then only costs its wake-ups.
#ifndef ASAPP_TRANSPORT_MPI_MPI_PROGRESS_H_
#define ASAPP_TRANSPORT_MPI_MPI_PROGRESS_H_

#include <mpi.h>

#include <atomic>
#include <thread>

namespace asapp::mpi {

class MpiProgressThread {
 public:
  /// Starts the thread when period > 0 (collective over comm: duplicates it).
  MpiProgressThread(MPI_Comm comm, double period);
  /// Stops and joins the thread, frees the duplicate (collective).
  ~MpiProgressThread();
  MpiProgressThread(const MpiProgressThread&) = delete;
  MpiProgressThread& operator=(const MpiProgressThread&) = delete;

  /// CPU seconds the thread used so far, and wall seconds since it started.
  double cpu_seconds() const { return cpu_seconds_.load(); }
  double wall_seconds() const;
  std::uint64_t wakeups() const { return wakeups_.load(); }

 private:
  void Run(double period);

  MPI_Comm comm_ = MPI_COMM_NULL;
  std::atomic<bool> stop_{false};
  std::atomic<double> cpu_seconds_{0.0};
  std::atomic<std::uint64_t> wakeups_{0};
  double start_ = 0.0;
  std::thread thread_;
};

}  // namespace asapp::mpi

#endif  // ASAPP_TRANSPORT_MPI_MPI_PROGRESS_H_
