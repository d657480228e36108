// The g2o fuzz loop (g2o_fuzz.h): seeded mutations of small valid graphs, each read and, when
// accepted, evaluated as `asapp eval` and started as `asapp solve` would. Every input must be
// accepted with finite weights, cost and gradient, or rejected with a short printable
// `fuzz.g2o:LINE: expected X, found 'Y'`; none may crash, abort or hang.
//
// Environment (scripts/fuzz-g2o sets these for long runs):
//   ASAPP_FUZZ_SEED=S            seed of the run (default below, so ctest runs are reproducible)
//   ASAPP_FUZZ_ITERATIONS=N      number of inputs (default 3000)
//   ASAPP_FUZZ_SECONDS=T         run for T seconds instead of N inputs
//   ASAPP_FUZZ_ONLY=K            replay input K of the run alone
//   ASAPP_FUZZ_INPUT_SECONDS=H   an input that takes longer than H seconds is a hang (default 30)
//   ASAPP_FUZZ_SAVE=FILE         where a failing input is written (default g2o_fuzz_failure.g2o)
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>

#include "graph/g2o_fuzz.h"

namespace asapp::fuzz {
namespace {

constexpr std::uint64_t kDefaultSeed = 20240518;

std::uint64_t EnvNumber(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::strtoull(v, nullptr, 10) : fallback;
}

std::string SavePath() {
  const char* v = std::getenv("ASAPP_FUZZ_SAVE");
  return v != nullptr && *v != '\0' ? v : "g2o_fuzz_failure.g2o";
}

// State the crash handler and the watchdog read. The handler may only use async-signal-safe
// calls, so the save path is fixed before the loop starts and numbers are formatted by hand.
std::string g_save_path;
const std::string* g_input = nullptr;
std::atomic<std::uint64_t> g_seed{0}, g_index{0};

void WriteAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n <= 0) return;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

void WriteText(int fd, const char* text) { WriteAll(fd, text, std::strlen(text)); }

void WriteNumber(int fd, std::uint64_t v) {
  char buf[24];
  std::size_t k = sizeof buf;
  do {
    buf[--k] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v > 0);
  WriteAll(fd, buf + k, sizeof buf - k);
}

/// Tells which input failed and writes it to the save file; safe inside a signal handler.
void ReportCurrentInput(const char* what) {
  WriteText(2, "\ng2o fuzz: ");
  WriteText(2, what);
  WriteText(2, " on input ");
  WriteNumber(2, g_index.load());
  WriteText(2, " of seed ");
  WriteNumber(2, g_seed.load());
  WriteText(2, " (replay: ASAPP_FUZZ_SEED=");
  WriteNumber(2, g_seed.load());
  WriteText(2, " ASAPP_FUZZ_ONLY=");
  WriteNumber(2, g_index.load());
  WriteText(2, "); input saved to ");
  WriteText(2, g_save_path.c_str());
  WriteText(2, "\n");
  if (g_input == nullptr) return;
  const int fd = ::open(g_save_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return;
  WriteAll(fd, g_input->data(), g_input->size());
  ::close(fd);
}

extern "C" void OnFatalSignal(int sig) {
  ReportCurrentInput(sig == SIGABRT ? "abort (SIGABRT)" : "crash (fatal signal)");
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

/// Aborts the process, after reporting the input, when one input runs longer than the limit.
class Watchdog {
 public:
  explicit Watchdog(double limit_seconds) : limit_(limit_seconds), thread_([this] { Run(); }) {}
  ~Watchdog() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  void Arm() { started_ns_.store(NowNs()); }
  void Disarm() { started_ns_.store(0); }

 private:
  static std::int64_t NowNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  void Run() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, std::chrono::milliseconds(100), [this] { return stop_; })) {
      const std::int64_t started = started_ns_.load();
      if (started != 0 && (NowNs() - started) * 1e-9 > limit_) {
        ReportCurrentInput("hang (input took longer than ASAPP_FUZZ_INPUT_SECONDS)");
        std::abort();
      }
    }
  }
  double limit_;
  std::atomic<std::int64_t> started_ns_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

std::size_t Pick(std::mt19937_64& rng, std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); }

// The checker itself: a valid graph passes, a malformed one is a clean rejection, and a
// rejection that breaks the rules would be reported (so the loop's checks can fail).
TEST(G2oFuzz, SeedsAreAcceptedAndTheChecksSeeBadInput) {
  for (const std::string& seed : SeedTexts()) {
    const Outcome o = CheckInput(seed, false);
    EXPECT_TRUE(o.accepted) << o.failure << "\n" << seed;
    EXPECT_EQ(o.failure, "");
    EXPECT_TRUE(o.chordal_ok);
  }
  const Outcome bad = CheckInput("EDGE_SE2 0 1 nan 0 0 1 0 0 1 0 1\n", false);
  EXPECT_FALSE(bad.accepted);
  EXPECT_EQ(bad.failure, "");
  // A warning is checked too: an unknown tag with escape bytes is quoted, so it passes.
  const Outcome warned = CheckInput("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n\x1b[2J 1 2\n", true);
  EXPECT_TRUE(warned.accepted);
  EXPECT_EQ(warned.failure, "");
}

TEST(G2oFuzz, MutatedGraphsAreAcceptedOrRejectedCleanly) {
  const std::uint64_t seed = EnvNumber("ASAPP_FUZZ_SEED", kDefaultSeed);
  const std::uint64_t iterations = EnvNumber("ASAPP_FUZZ_ITERATIONS", 3000);
  const std::uint64_t seconds = EnvNumber("ASAPP_FUZZ_SECONDS", 0);
  const char* only = std::getenv("ASAPP_FUZZ_ONLY");
  const std::uint64_t first = only != nullptr && *only != '\0' ? std::strtoull(only, nullptr, 10) : 0;
  const std::uint64_t last = only != nullptr && *only != '\0' ? first + 1 : (seconds > 0 ? UINT64_MAX : iterations);
  g_save_path = SavePath();
  g_seed = seed;
  for (int sig : {SIGSEGV, SIGABRT, SIGFPE, SIGBUS, SIGILL}) std::signal(sig, OnFatalSignal);
  Watchdog watchdog(static_cast<double>(EnvNumber("ASAPP_FUZZ_INPUT_SECONDS", 30)));

  const std::vector<std::string> seeds = SeedTexts();
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t inputs = 0, accepted = 0, chordal_ok = 0, failures = 0;
  double slowest = 0.0;
  for (std::uint64_t index = first; index < last; ++index) {
    if (seconds > 0 && std::chrono::steady_clock::now() - start > std::chrono::seconds(seconds)) break;
    std::mt19937_64 rng = InputRng(seed, index);
    const std::string input = Mutate(seeds[Pick(rng, seeds.size())], rng);
    const bool allow_unknown_tags = Pick(rng, 2) == 1;
    g_index = index;
    g_input = &input;
    const auto t0 = std::chrono::steady_clock::now();
    watchdog.Arm();
    Outcome o;
    try {
      o = CheckInput(input, allow_unknown_tags);
    } catch (const std::exception& e) {  // the downstream steps must not throw on accepted input
      o.failure = std::string("exception after the reader accepted the input: ") + e.what();
    }
    watchdog.Disarm();
    slowest = std::max(slowest, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ++inputs;
    accepted += o.accepted ? 1 : 0;
    chordal_ok += o.chordal_ok ? 1 : 0;
    if (!o.failure.empty()) {
      ReportCurrentInput("check failed");
      ADD_FAILURE() << "input " << index << " of seed " << seed << ": " << o.failure;
      if (++failures >= 5) break;  // one saved input is enough to debug; stop the flood
    }
    g_input = nullptr;
  }
  g_input = nullptr;
  std::printf("g2o fuzz: seed %llu, %llu inputs, %llu accepted (%llu with a finite chordal start), slowest %.3f s\n",
              static_cast<unsigned long long>(seed), static_cast<unsigned long long>(inputs),
              static_cast<unsigned long long>(accepted), static_cast<unsigned long long>(chordal_ok), slowest);
  if (only == nullptr && inputs >= 1000) {
    // The mutations must leave enough inputs valid for the downstream checks to run, and break
    // enough of them for the rejection checks to run.
    EXPECT_GT(accepted, inputs / 20) << "too few mutated inputs parse; the downstream checks barely ran";
    EXPECT_LT(accepted, inputs - inputs / 20) << "too few mutated inputs are rejected";
  }
}

}  // namespace
}  // namespace asapp::fuzz
