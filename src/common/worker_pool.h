// Private to the library: a few persistent workers that run one loop over items at a time, for
// work split into rounds too short to start threads for (the team refinement's robot loops,
// docs/REFINEMENT.md). Workers spin (yielding) between rounds while the pool lives,
// so keep a pool only for the length of a burst of rounds.
#ifndef ASAPP_SRC_COMMON_WORKER_POOL_H_
#define ASAPP_SRC_COMMON_WORKER_POOL_H_

#include <atomic>
#include <functional>
#include <thread>
#include <vector>

namespace asapp {
namespace internal {

class WorkerPool {
 public:
  /// `threads` in all, the caller of Run included (1: Run is a plain loop).
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Calls fn(k) for k = 0..n-1, items spread over the workers and the caller; returns when all
  /// are done. fn must not throw. Not reentrant.
  void Run(int n, const std::function<void(int)>& fn);

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

 private:
  void Work();
  void Drain();

  std::vector<std::thread> workers_;
  const std::function<void(int)>* fn_ = nullptr;
  int n_ = 0;
  std::atomic<int> next_{0};
  std::atomic<int> done_{0};
  std::atomic<int> finished_{0};  // workers out of this round's Drain
  std::atomic<unsigned> generation_{0};
  std::atomic<bool> quit_{false};
};

}  // namespace internal
}  // namespace asapp

#endif  // ASAPP_SRC_COMMON_WORKER_POOL_H_
