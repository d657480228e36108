// The transport contract (transport_contract.h) on the backends that run inside one process:
// - the in-process network, plain and coalescing (as the `threads` executor builds it); its
//   robots play their parts on one thread each, as under that executor;
// - when built, LCM over memq://: every endpoint on one LCM instance without receive threads,
//   the parts played one after another on the test's thread (any Poll dispatches for all).
// The MPI backend runs the same checks under mpiexec (tests/mpi/transport_contract_test.cc).
#include <gtest/gtest.h>

#include <stdexcept>
#include <thread>

#include "asapp/config.h"
#include "asapp/transport/in_process_network.h"
#include "transport/transport_contract.h"

#if ASAPP_WITH_LCM
#include <lcm/lcm-cpp.hpp>

#include "asapp/transport/lcm_transport.h"
#endif

namespace asapp::contract {
namespace {

/// Endpoints of every robot in this process.
class LocalTeam : public Team {
 public:
  explicit LocalTeam(bool threaded) : threaded_(threaded) {}

  void Phase(const std::vector<Part>& parts) override {
    std::vector<std::thread> threads;
    for (const Part& part : parts) {
      for (int robot : part.robots) {
        Transport& t = *endpoints_[static_cast<std::size_t>(robot)];
        if (threaded_) {
          threads.emplace_back([&part, &t, robot] { part.play(robot, t); });
        } else {
          part.play(robot, t);
        }
      }
    }
    for (std::thread& thread : threads) thread.join();
  }

 protected:
  std::vector<Transport*> endpoints_;

 private:
  bool threaded_;
};

class InProcessTeam : public LocalTeam {
 public:
  InProcessTeam(const TeamOptions& o, bool coalesce)
      : LocalTeam(true), network_(Line(), InProcessNetworkOptions{o.latency, coalesce}) {
    for (int a = 0; a < kRobots; ++a) {
      owned_.push_back(network_.Endpoint(a));
      endpoints_.push_back(owned_.back().get());
    }
  }

 private:
  InProcessNetwork network_;
  std::vector<std::unique_ptr<Transport>> owned_;
};

/// `coalesce`: as the threads executor builds it (a poll hands on only the newest separators of
/// each sender), which gives up delivering every message.
Backend InProcessBackend(bool coalesce) {
  Backend b;
  b.name = coalesce ? "in_process_coalescing" : "in_process";
  b.promises.every_message = !coalesce;
  b.promises.sequence_intact = true;
  b.promises.stamps_intact = true;
  b.promises.latency = true;
  b.make = [coalesce](const TeamOptions& o) -> std::unique_ptr<Team> {
    return std::make_unique<InProcessTeam>(o, coalesce);
  };
  return b;
}

#if ASAPP_WITH_LCM
/// LCM endpoints with the production options, except the URL and the receive thread.
class LcmTeam : public LocalTeam {
 public:
  LcmTeam() : LocalTeam(false), bus_("memq://") {
    for (int a = 0; a < kRobots; ++a) {
      LcmTransportOptions o;
      o.url = "memq://";
      o.team = "contract";
      o.robot = a;
      o.num_robots = kRobots;
      o.d = kD;
      o.r = kR;
      o.neighbours = Line()[static_cast<std::size_t>(a)];
      o.receive_thread = false;
      std::string error;
      owned_.push_back(LcmTransport::CreateShared(o, &bus_, &error));
      if (!owned_.back()) throw std::runtime_error("LCM endpoint " + std::to_string(a) + ": " + error);
      endpoints_.push_back(owned_.back().get());
    }
  }

 private:
  lcm::LCM bus_;  // outlives the endpoints (declared first)
  std::vector<std::unique_ptr<LcmTransport>> owned_;
};

Backend LcmMemqBackend() {
  Backend b;
  b.name = "lcm_memq";  // newest-wins per sender, receiver-side sequences, its own send times
  b.make = [](const TeamOptions&) -> std::unique_ptr<Team> { return std::make_unique<LcmTeam>(); };
  b.unavailable = [] { return lcm::LCM("memq://").good() ? std::string() : std::string("memq:// does not open"); };
  return b;
}
#endif

std::vector<Backend> Backends() {
  std::vector<Backend> all = {InProcessBackend(false), InProcessBackend(true)};
#if ASAPP_WITH_LCM
  all.push_back(LcmMemqBackend());
#endif
  return all;
}

INSTANTIATE_TEST_SUITE_P(Backends, TransportContract, ::testing::ValuesIn(Backends()), BackendName);

}  // namespace
}  // namespace asapp::contract
