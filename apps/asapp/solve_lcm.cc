#include "solve_lcm.h"

#include <sys/stat.h>

#include <cctype>
#include <fstream>
#include <iterator>
#include <iostream>
#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/common/file_util.h"
#include "asapp/common/logging.h"
#include "asapp/config.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "cli_common.h"
#include "solve_output.h"

#if ASAPP_WITH_LCM
#include "asapp/engine/lcm_executor.h"
#endif

namespace asapp::cli {

void AddLcmFlags(CLI::App* cmd, LcmCliFlags* f) {
  cmd->add_option("--lcm-url", f->url, "LCM provider URL (lcm only); udpm needs a multicast route")->capture_default_str();
  cmd->add_option("--team", f->team, "Channel prefix of the team (lcm only): two teams can share a network")
      ->capture_default_str();
  cmd->add_option("--lcm-min-interval", f->min_interval,
                  "lcm: seconds between two separator messages of a robot at least; newer sets published sooner "
                  "replace the held one (newest wins), so fast robots do not flood the network; 0 = every publication")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_flag("--gather", f->gather,
                "lcm: robot 0 collects every robot's final poses and writes the full outputs (else each process "
                "writes its own robot's part)");
  cmd->add_option("--team-key", f->team_key_file,
                  "lcm: file holding the team's shared secret (>= 16 bytes, e.g. `head -c 32 /dev/urandom > "
                  "team.key`); every message is then authenticated (HMAC-SHA256) and unauthenticated ones are "
                  "dropped. Without a key anyone who reaches the multicast group can inject messages. "
                  "Default: $ASAPP_TEAM_KEY_FILE")
      ->envname("ASAPP_TEAM_KEY_FILE");
  cmd->add_flag("--trace-snapshots", f->trace_snapshots,
                "lcm evaluation mode: robots share lifted snapshots every --trace-period so robot 0 can write a "
                "global trace.csv (private poses leave the robots)");
}

std::vector<std::uint8_t> ReadTeamKeyFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InvalidInput("--team-key " + path + ": cannot read the file");
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0)
    Log(LogLevel::kSummary, "warning: --team-key " + path + " is readable by other users (chmod 600 it)");
  std::ifstream in(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in && !in.eof()) throw InvalidInput("--team-key " + path + ": cannot read the file");
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  if (text.size() < 16)
    throw InvalidInput("--team-key " + path + ": a team key needs at least 16 bytes, found " + std::to_string(text.size()));
  return std::vector<std::uint8_t>(text.begin(), text.end());
}

#if ASAPP_WITH_LCM
namespace {

nlohmann::json CountersJson(const LcmTransportCounters& c) {
  return {{"messages_sent", c.messages_sent},         {"bytes_sent", c.bytes_sent},
          {"messages_received", c.messages_received}, {"bytes_received", c.bytes_received},
          {"injected_drops", c.injected_drops},       {"malformed", c.malformed},
          {"rejected", c.rejected},                   {"stale", c.stale},
          {"own", c.own},                             {"impostors", c.impostors},
          {"unauthenticated", c.unauthenticated},     {"implausible", c.implausible},
          {"unconfirmed", c.unconfirmed},
          {"accepted", c.accepted},                   {"coalesced", c.coalesced},
          {"latency_median_s", c.latency_median_s},
          {"latency_p99_s", c.latency_p99_s}};
}

/// This robot's own summary (robot_K.summary.json).
nlohmann::json OwnSummary(const LcmRobotOutcome& o, const SolveOptions& s, const LcmCliFlags& f) {
  const SolveResult& r = o.result;
  const RobotReport& t = r.robots.empty() ? RobotReport{} : r.robots.front();
  nlohmann::json j;
  j["robot"] = o.robot;
  j["robots"] = s.robots;
  j["executor"] = "lcm";
  j["termination"] = TerminationName(r.termination);
  if (!r.message.empty()) j["message"] = r.message;
  j["step"] = JsonNumber(r.step);
  j["step_rule"] = StepRuleName(r.step_rule);
  j["init"] = r.init;
  j["updates"] = t.updates;
  j["rate_hz"] = JsonNumber(r.rate_hz);
  j["local_gradnorm"] = JsonNumber(t.final_local_gradnorm);
  j["rounding"] = o.anchor_final ? "anchor (robot 0's final)" : "anchor (robot 0's latest)";
  j["seconds"] = {{"init", r.seconds_init}, {"factorize", r.seconds_factorize}, {"optimize", r.seconds_optimize}};
  j["telemetry"] = RobotTelemetryJson(t);
  j["lcm"] = CountersJson(o.counters);
  j["lcm"]["url"] = f.url;
  j["lcm"]["team"] = f.team;
  j["lcm"]["drop_rate"] = s.drop_rate;
  j["lcm"]["min_publish_interval"] = f.min_interval;
  j["lcm"]["authenticated"] = !f.team_key_file.empty();
  nlohmann::json peers = nlohmann::json::array();
  for (const LcmHello& h : o.peers) peers.push_back({{"robot", h.robot}, {"poses", h.num_poses}, {"neighbours", h.neighbours}});
  j["peers_heard"] = peers;
  AddVerificationKeys(o.result, &j);  // --verify: every robot ends with the team's verdict
  return j;
}

}  // namespace

int RunSolveLcm(const LcmSolveInputs& in, const SolveOptions& s, const LcmCliFlags& f, const std::atomic<bool>* interrupt) {
  if (s.robot < 0) throw InvalidInput("--transport lcm needs --robot K (this process's robot, 0..--robots - 1)");
  const std::string path = s.robot_graph.empty() ? in.graph : s.robot_graph;
  const PoseGraph graph = ReadG2o(path);
  Poses initial, reference;
  if (!in.initial.empty()) initial = ReadG2oEstimate(in.initial, graph);
  if (!in.reference.empty()) reference = ReadG2oEstimate(in.reference, graph);
  SolveOptions options = s;
  if (in.certify && s.robot == 0 && s.robot_graph.empty()) {
    const CertifySummary c = SolveCertified(graph, CertifyOptions{});
    Log(LogLevel::kSummary, "certify: " + c.BriefReport());
    if (c.certified) {
      options.f_star = c.f_star;
      if (in.reference.empty()) reference = c.poses;
    }
  }
  LcmRunOptions lo;
  lo.url = f.url;
  lo.team = f.team;
  lo.drop_rate = options.drop_rate;
  lo.min_publish_interval = f.min_interval;
  lo.gather = f.gather;
  lo.trace_snapshots = f.trace_snapshots;
  if (!f.team_key_file.empty()) lo.team_key = ReadTeamKeyFile(f.team_key_file);
  {
    std::ostringstream head;
    head << "asapp solve " << path << " (robot " << s.robot << " of " << s.robots << " over LCM): " << graph.num_poses()
         << " poses, " << graph.num_measurements() << " edges, " << graph.dim() << "D\n  " << options;
    Log(LogLevel::kSummary, head.str());
  }
  const LcmRobotOutcome o = RunLcmRobot(graph, options, lo, in.initial.empty() ? nullptr : &initial, interrupt);
  const SolveResult& r = o.result;

  // Every process: its own robot's part.
  CreateDirectories(in.out);
  const std::string stem = in.out + "/robot_" + std::to_string(o.robot);
  nlohmann::json own = OwnSummary(o, options, f);
  if (!o.own_estimate.empty()) {
    std::vector<std::uint64_t> ids;
    for (std::size_t p : o.own_poses) ids.push_back(graph.id(p));
    const PoseGraph own_graph(graph.dim(), ids, {});
    std::ostringstream g2o;
    WriteG2oPoses(g2o, own_graph, o.own_estimate);
    WriteFileAtomically(stem + ".g2o", g2o.str());
    std::vector<std::size_t> all(ids.size());
    for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
    WriteFileAtomically(stem + ".tum", TumLines(own_graph, all, o.own_estimate));
  }
  WriteFileAtomically(stem + ".summary.json", own.dump(2) + "\n");
  std::string wrote = stem + ".{g2o,tum,summary.json}";

  // Robot 0 with a complete gather: the full outputs.
  nlohmann::json summary = own;
  if (o.robot == 0 && o.gathered && !r.poses.empty()) {
    const Partition partition = PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : options.robots);
    summary = SolveSummaryJson(graph, options, r, reference.empty() ? nullptr : &reference);
    summary["lcm"] = own["lcm"];
    WriteSolveOutputs(in.out, graph, partition, options, r, &summary);
    wrote += ", " + in.out + "/" + SolveFilesWritten(r);
    const std::string robust = RobustClosingLines(r);  // each line after a newline
    if (!robust.empty()) Log(LogLevel::kSummary, robust.substr(1));
  } else if (o.robot == 0 && f.trace_snapshots && !r.trace.empty()) {
    WriteFileAtomically(in.out + "/trace.csv", TraceCsv(r, options.f_star));
    wrote += ", " + in.out + "/trace.csv";
  }
  Log(LogLevel::kSummary, "wrote " + wrote);
  if (in.json) {
    std::cout << summary.dump(2) << std::endl;
  } else if (GetLogLevel() != LogLevel::kSilent) {
    nlohmann::json brief;
    for (const char* key : {"robot", "termination", "updates", "local_gradnorm", "rate_hz", "step", "cost",
                            "optimality_gap", "gradnorm"})
      if (summary.contains(key)) brief[key] = summary[key];
    PrintResult(brief, false);
  }
  if (r.termination == TerminationReason::kFailed) {
    std::cerr << "asapp: solve failed (robot " << o.robot << "): " << r.message << std::endl;
    return kExitSolverFailed;
  }
  if (o.robot == 0 && f.gather && !o.gathered) {
    std::cerr << "asapp: " << r.message << std::endl;
    return kExitSolverFailed;
  }
  return r.termination == TerminationReason::kInterrupted ? kExitInterrupted : kExitSuccess;
}

#else

int RunSolveLcm(const LcmSolveInputs&, const SolveOptions&, const LcmCliFlags&, const std::atomic<bool>*) {
  throw InvalidInput("this build of asapp has no LCM transport (configured with -DASAPP_WITH_LCM=OFF)");
}

#endif

}  // namespace asapp::cli
