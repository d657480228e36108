/// \file
/// RobotReport as a fixed-length vector of doubles: the one encoding of a robot's record that the
/// process executors send (MPI gathers the numbers, LCM carries them in its gather message as an
/// opaque array). A new field is added to RobotReport and to ForEachReportField, nothing else.
/// Internal to the engine (not installed).
#ifndef ASAPP_ENGINE_ROBOT_REPORT_CODEC_H_
#define ASAPP_ENGINE_ROBOT_REPORT_CODEC_H_

#include <cstddef>
#include <string>
#include <vector>

#include "asapp/engine/solve_result.h"

namespace asapp {

/// How many numbers EncodeRobotReport produces.
std::size_t RobotReportSize();

/// The report's fields in a fixed order: counts and codes as exact doubles (below 2^53), unset
/// times as -1 (times on the team clock are >= 0), an unknown local gradnorm (+inf: no update
/// yet, e.g. a time limit before the first) as -1 too.
std::vector<double> EncodeRobotReport(const RobotReport& report);

/// The inverse of EncodeRobotReport. False with `why` (nothing promised about *report) when the
/// length differs, a count is not a non-negative integer, a code is out of range or a value is
/// not finite: a peer's record is checked like its poses.
bool DecodeRobotReport(const double* values, std::size_t size, RobotReport* report, std::string* why);

}  // namespace asapp

#endif  // ASAPP_ENGINE_ROBOT_REPORT_CODEC_H_
