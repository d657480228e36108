// LcmTransportOptions and the channel names of a team (see include/asapp/transport/lcm_transport.h).
#include "asapp/transport/lcm_transport.h"

#include <ostream>
#include <regex>
#include <string>

namespace asapp {

std::string LcmSeparatorChannel(const std::string& team, int robot) { return team + "/sep/" + std::to_string(robot); }
std::string LcmStatusChannel(const std::string& team) { return team + "/status"; }
std::string LcmHelloChannel(const std::string& team) { return team + "/hello"; }
std::string LcmTeamChannel(const std::string& team) { return team + "/team"; }
std::string LcmGatherChannel(const std::string& team) { return team + "/gather"; }

bool LcmTransportOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  if (url.empty()) return fail("expected an LCM URL (e.g. udpm://239.255.76.67:7667?ttl=0), found ''");
  if (team.empty() || !std::regex_match(team, std::regex("[A-Za-z0-9_-]+")))
    return fail("expected --team made of letters, digits, '_' or '-', found '" + team + "'");
  if (num_robots < 1 || robot < 0 || robot >= num_robots)
    return fail("expected --robot in 0.." + std::to_string(num_robots - 1) + ", found '" + std::to_string(robot) + "'");
  if (d != 2 && d != 3) return fail("pose dimension must be 2 or 3");
  if (r < d) return fail("rank must be >= d");
  for (double p : {drop_rate, duplicate_rate, reorder_rate})
    if (!(p >= 0.0 && p < 1.0)) return fail("expected --drop-rate in [0, 1), found '" + std::to_string(p) + "'");
  for (int n : neighbours)
    if (n < 0 || n >= num_robots || n == robot) return fail("neighbour " + std::to_string(n) + " out of range");
  if (max_message_bytes < 1024) return fail("max_message_bytes must be >= 1024");
  if (!(min_publish_interval >= 0.0)) return fail("min_publish_interval must be >= 0");
  if (!team_key.empty() && team_key.size() < kMinTeamKeyBytes)
    return fail("a team key needs at least " + std::to_string(kMinTeamKeyBytes) + " bytes, found " +
                std::to_string(team_key.size()));
  return true;
}

std::ostream& operator<<(std::ostream& os, const LcmTransportOptions& o) {
  os << "lcm " << o.url << " team '" << o.team << "' robot " << o.robot << "/" << o.num_robots;
  if (o.drop_rate > 0.0) os << " drop-rate " << o.drop_rate;
  if (o.duplicate_rate > 0.0) os << " duplicate-rate " << o.duplicate_rate;
  if (o.reorder_rate > 0.0) os << " reorder-rate " << o.reorder_rate;
  os << (o.team_key.empty() ? " unauthenticated" : " authenticated (team key)");
  return os << " max message " << o.max_message_bytes << " B";
}

}  // namespace asapp
