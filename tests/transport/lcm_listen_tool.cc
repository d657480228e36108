// asapp_lcm_listen URL TEAM SECONDS_IDLE: subscribes to every channel of TEAM, checks the wire
// layout and decodes each message with the generated types, and prints
// "decoded N failed M" when nothing arrived for SECONDS_IDLE seconds (at most 60 s in all).
// Used by the logger/logplayer test: what lcm-logger recorded must replay into a decoder.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "lcm_wire.h"

namespace {

struct Listener {
  std::string team;
  long decoded = 0, failed = 0;
  std::chrono::steady_clock::time_point last = std::chrono::steady_clock::now();

  template <typename T>
  bool Decode(const lcm::ReceiveBuffer* rb, asapp::lcm_wire::WireType type) {
    if (!asapp::lcm_wire::CheckLayout(type, rb->data, rb->data_size)) return false;
    T msg;
    return msg.decode(rb->data, 0, static_cast<int>(rb->data_size)) == static_cast<int>(rb->data_size);
  }

  void On(const lcm::ReceiveBuffer* rb, const std::string& channel) {
    using asapp::lcm_wire::WireType;
    last = std::chrono::steady_clock::now();
    const std::string rest = channel.substr(team.size() + 1);
    bool ok = false;
    if (rest.rfind("sep/", 0) == 0) {
      ok = Decode<asapp_lcm::separators_t>(rb, WireType::kSeparators);
    } else if (rest == "status") {
      ok = Decode<asapp_lcm::status_t>(rb, WireType::kStatus);
    } else if (rest == "hello") {
      ok = Decode<asapp_lcm::hello_t>(rb, WireType::kHello);
    } else if (rest == "team") {
      ok = Decode<asapp_lcm::team_t>(rb, WireType::kTeam);
    } else if (rest == "gather") {
      ok = Decode<asapp_lcm::gather_t>(rb, WireType::kGather);
    } else if (rest == "verify") {  // the rounds' and the verification's link
      ok = Decode<asapp_lcm::verify_t>(rb, WireType::kVerify);
    }
    ++(ok ? decoded : failed);
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: asapp_lcm_listen URL TEAM SECONDS_IDLE\n");
    return 2;
  }
  lcm::LCM lcm(argv[1]);
  if (!lcm.good()) {
    std::fprintf(stderr, "cannot open %s\n", argv[1]);
    return 1;
  }
  Listener l;
  l.team = argv[2];
  const double idle = std::atof(argv[3]);
  lcm.subscribe(l.team + "/.*", &Listener::On, &l);
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    lcm.handleTimeout(50);
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - l.last).count() > idle ||
        std::chrono::duration<double>(now - start).count() > 60.0)
      break;
  }
  std::printf("decoded %ld failed %ld\n", l.decoded, l.failed);
  return 0;
}
