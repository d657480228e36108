// asapp_lcm_forge URL TEAM GRAPH ROBOTS SECONDS MODE: a hostile peer on a team's LCM channels, for
// the hostile-peer test (lcm_hostile_test.cc). It listens like any process on the network can
// (learning each robot's boot and sequences from its traffic) and for SECONDS publishes, every
// 20 ms, the forgeries of docs/SECURITY.md "What was tried":
//   lockout  a status of robot 1 with a boot a year ahead; separators of robot 1 with a sequence
//            no robot reaches; a "restart" of robot 2 (a fresh boot, one message per period); a
//            team record "of robot 0" (another lift, a boot a minute ahead) in its first 0.3 s
//   gather   a final pose set "from robot 1" (its poses by the partition of GRAPH, values moved
//            by metres) before the real one
//   keyed    everything above plus a forged `done` of robots 1 and 2, separators of robot 2
//            naming robot 1's poses, a team record, messages tagged with a wrong key, and replays
//            of the real (tagged) datagrams it recorded
// MODE is "unkeyed" (lockout + gather: what admission must stop without a key) or "keyed" (all).
// Prints "forged N replayed M" at the end.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "engine/robot_report_codec.h"
#include "lcm_auth.h"
#include "lcm_wire.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Sniffer {
  std::string team;
  std::mutex mutex;
  std::map<int, std::int64_t> boot, sequence;       // newest seen per robot
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> recorded;  // real datagrams, for replay
  void On(const lcm::ReceiveBuffer* rb, const std::string& channel) {
    const auto* p = static_cast<const std::uint8_t*>(rb->data);
    std::lock_guard<std::mutex> lock(mutex);
    if (recorded.size() < 2000) recorded.emplace_back(channel, std::vector<std::uint8_t>(p, p + rb->data_size));
    if (channel == team + "/status") {
      asapp_lcm::status_t s;
      if (s.decode(rb->data, 0, static_cast<int>(rb->data_size)) > 0) {
        boot[s.robot] = s.boot;
        sequence[s.robot] = std::max(sequence[s.robot], s.sequence);
      }
    }
  }
};

std::uint64_t NowMicros() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: asapp_lcm_forge URL TEAM GRAPH ROBOTS SECONDS keyed|unkeyed\n");
    return 2;
  }
  lcm::LCM lcm(argv[1]);
  if (!lcm.good()) return 1;
  const std::string team = argv[2], mode = argv[6];
  const asapp::PoseGraph graph = asapp::ReadG2o(argv[3]);
  const int robots = std::atoi(argv[4]);
  const double seconds = std::atof(argv[5]);
  const bool keyed = mode == "keyed";
  const asapp::Partition partition = asapp::PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : robots);
  const int d = graph.dim(), r = d + 2;  // the solve's default rank
  Sniffer sniffer;
  sniffer.team = team;
  lcm.subscribe(team + "/.*", &Sniffer::On, &sniffer);
  std::thread receiver([&] {
    const auto end = Clock::now() + std::chrono::duration<double>(seconds + 1.0);
    while (Clock::now() < end) lcm.handleTimeout(20);
  });
  long forged = 0, replayed = 0;
  const std::vector<std::uint8_t> wrong_key(32, 0x5a);
  auto raw = [&](const std::string& channel, std::vector<std::uint8_t> bytes, bool wrong_tag) {
    if (wrong_tag) asapp::lcm_auth::Seal(wrong_key, channel, &bytes);
    lcm.publish(channel, bytes.data(), static_cast<unsigned>(bytes.size()));
    ++forged;
  };
  auto encode = [](const auto& msg) {
    std::vector<std::uint8_t> b(static_cast<std::size_t>(msg.getEncodedSize()));
    msg.encode(b.data(), 0, static_cast<int>(b.size()));
    return b;
  };
  const std::uint64_t forged_boot0 = NowMicros() + 60ull * 1000000;  // a minute ahead: plausible
  const auto start = Clock::now();
  std::uint64_t round = 0;
  while (std::chrono::duration<double>(Clock::now() - start).count() < seconds) {
    ++round;
    std::int64_t boot1 = 0, seq1 = 0, boot2 = 0;
    {
      std::lock_guard<std::mutex> lock(sniffer.mutex);
      boot1 = sniffer.boot.count(1) ? sniffer.boot[1] : 0;
      seq1 = sniffer.sequence.count(1) ? sniffer.sequence[1] : 0;
      boot2 = sniffer.boot.count(2) ? sniffer.boot[2] : 0;
    }
    const bool tag = keyed && round % 2 == 0;  // keyed mode: half of it tagged under a wrong key
    // Lockout: a boot a year ahead, a sequence beyond reach, a one-message "restart".
    asapp::StatusMessage s;
    s.robot = 1;
    s.sequence = 1;
    s.done = true;
    s.ready = true;
    raw(team + "/status", encode(asapp::lcm_wire::EncodeStatus(s, robots, NowMicros() + 365ull * 86400 * 1000000)), tag);
    asapp::SeparatorMessage m;
    m.robot = 1;
    m.sequence = 1ull << 60;
    m.d = d;
    m.r = r;
    const auto& own1 = partition.poses_of_robot[1];
    for (std::size_t k = 0; k < std::min<std::size_t>(own1.size(), 4); ++k) m.poses.push_back(graph.id(own1[k]));
    m.values = asapp::Matrix::Constant(r, (d + 1) * static_cast<asapp::Index>(m.poses.size()), 7.0);
    if (boot1 > 0)
      for (const auto& c : asapp::lcm_wire::EncodeSeparators(m, robots, static_cast<std::uint64_t>(boot1), 1000))
        raw(team + "/sep/1", encode(c), tag);
    s.robot = 2;
    s.sequence = round;
    s.done = false;
    raw(team + "/status", encode(asapp::lcm_wire::EncodeStatus(s, robots, NowMicros())), tag);
    // A team record "from robot 0" with a lift of its own, at a boot of its own, before the team
    // starts (a forger that keeps impersonating robot 0 cannot be told from it without a key).
    if (std::chrono::duration<double>(Clock::now() - start).count() < 0.3) {
      asapp::LcmTeamRecord t;
      t.lift = asapp::Matrix::Identity(r, d);
      t.lift.col(0).swap(t.lift.col(1));  // orthonormal, but not robot 0's draw
      asapp::lcm_wire::Expect self;
      self.robot = 0;
      self.num_robots = robots;
      self.d = d;
      self.r = r;
      raw(team + "/team", encode(asapp::lcm_wire::EncodeTeam(t, self, forged_boot0, round)), tag);
    }
    // Gather: robot 1's final poses, moved.
    if (boot1 > 0) {
      asapp::LcmPoseSet set;
      set.final = true;
      set.sequence = round;
      for (std::size_t p : own1) set.pose_ids.push_back(graph.id(p));
      set.values = asapp::Matrix::Random(r, (d + 1) * static_cast<asapp::Index>(own1.size())) * 5.0;
      set.report = asapp::EncodeRobotReport(asapp::RobotReport{});
      asapp::lcm_wire::Expect self;
      self.robot = 1;
      self.num_robots = robots;
      self.d = d;
      self.r = r;
      for (const auto& c : asapp::lcm_wire::EncodePoseSet(set, self, static_cast<std::uint64_t>(boot1), 200))
        raw(team + "/gather", encode(c), tag);
    }
    if (keyed) {
      // A forged done of robots 1 and 2 at their real boots; robot 2 naming robot 1's poses.
      for (int robot : {1, 2}) {
        const std::int64_t b = robot == 1 ? boot1 : boot2;
        if (b <= 0) continue;
        s.robot = robot;
        s.sequence = seq1 + 1;
        s.done = true;
        raw(team + "/status", encode(asapp::lcm_wire::EncodeStatus(s, robots, static_cast<std::uint64_t>(b))), tag);
      }
      if (boot2 > 0) {
        m.robot = 2;
        m.sequence = round;
        for (const auto& c : asapp::lcm_wire::EncodeSeparators(m, robots, static_cast<std::uint64_t>(boot2), 1000))
          raw(team + "/sep/2", encode(c), tag);
      }
      // Replays of recorded real datagrams (tags intact).
      std::vector<std::pair<std::string, std::vector<std::uint8_t>>> copy;
      {
        std::lock_guard<std::mutex> lock(sniffer.mutex);
        if (!sniffer.recorded.empty()) copy.push_back(sniffer.recorded[round % sniffer.recorded.size()]);
      }
      for (auto& [channel, bytes] : copy) {
        lcm.publish(channel, bytes.data(), static_cast<unsigned>(bytes.size()));
        ++replayed;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  receiver.join();
  std::printf("forged %ld replayed %ld\n", forged, replayed);
  return 0;
}
