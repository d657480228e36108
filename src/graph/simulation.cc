// The simulated multi-robot lawn-mower scenario (simulation.h).
#include "asapp/graph/simulation.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <ostream>
#include <sstream>
#include <utility>
#include <vector>

#include "asapp/common/check.h"
#include "asapp/common/errors.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/symbol_key.h"

namespace asapp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr int kMaxRobots = 26;                // one lower-case symbol letter per robot
constexpr double kMaxRotationNoiseDeg = 90.0; // beyond this the noise is close to uniform on SO(3)
constexpr double kRadiusSlack = 1e-9;         // relative slack so grid distances of exactly r count

// A uniform double in [0, 1) from the top 53 bits of one 64-bit draw.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// A standard normal by Box-Muller from two uniforms (the sine branch is discarded, so there is no
// hidden state): sqrt(-2 ln u1) cos(2 pi u2) with u1 in (0, 1].
double StandardNormal(std::mt19937_64& rng) {
  const double u1 = 1.0 - Uniform01(rng);
  const double u2 = Uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

// A cell of the integer grid.
using Cell = std::array<long, 3>;

// The cells of one robot's lawn-mower path in its own slab (x in [0, L), y in [0, rows), z >= 0).
std::vector<Cell> LawnMowerCells(const SimulationOptions& o) {
  const long L = o.row_length, rows = o.rows_per_layer, per_layer = L * rows;
  std::vector<Cell> layer;  // boustrophedon over one layer: row y along +x when y is even, else -x
  layer.reserve(static_cast<std::size_t>(per_layer));
  for (long y = 0; y < rows; ++y)
    for (long k = 0; k < L; ++k) layer.push_back({y % 2 == 0 ? k : L - 1 - k, y, 0});
  std::vector<Cell> cells;
  cells.reserve(static_cast<std::size_t>(o.poses_per_robot));
  for (long k = 0; k < o.poses_per_robot; ++k) {
    const long z = k / per_layer, pos = k % per_layer;
    Cell c = layer[static_cast<std::size_t>(z % 2 == 0 ? pos : per_layer - 1 - pos)];  // odd layers reversed
    c[2] = z;
    cells.push_back(c);
  }
  return cells;
}

// Yaw rotation by a multiple of 90 degrees, with exact entries: (c, s) = (cos, sin) in {-1, 0, 1}.
Matrix YawRotation(double c, double s) {
  Matrix R = Matrix::Identity(3, 3);
  R(0, 0) = c;
  R(0, 1) = -s;
  R(1, 0) = s;
  R(1, 1) = c;
  return R;
}

// True poses of one robot whose slab starts at x = x0 (in cells): positions spacing * cell, the
// body x axis along the next horizontal step (vertical steps and the last pose keep the heading).
Poses RobotTrajectory(const SimulationOptions& o, long x0) {
  const std::vector<Cell> cells = LawnMowerCells(o);
  Poses poses;
  poses.reserve(cells.size());
  double c = 1.0, s = 0.0;  // heading +x until the first horizontal step says otherwise
  for (std::size_t k = 0; k < cells.size(); ++k) {
    if (k + 1 < cells.size()) {
      const long dx = cells[k + 1][0] - cells[k][0], dy = cells[k + 1][1] - cells[k][1];
      if (dx != 0 || dy != 0) {
        c = static_cast<double>(dx);
        s = static_cast<double>(dy);
      }
    }
    Vector t(3);
    t << o.grid_spacing * static_cast<double>(x0 + cells[k][0]), o.grid_spacing * static_cast<double>(cells[k][1]),
        o.grid_spacing * static_cast<double>(cells[k][2]);
    poses.push_back(Pose{YawRotation(c, s), t});
  }
  return poses;
}

// All pairs i < j of non-consecutive poses (consecutive = odometry of one robot) whose true
// positions are within the radius, in ascending (i, j) order. A spatial hash with cells of the
// radius' size keeps this linear in the number of poses.
std::vector<std::pair<std::size_t, std::size_t>> LoopClosureCandidates(const SimulationOptions& o,
                                                                       const Poses& truth) {
  const double r = o.loop_closure_radius, r_test = r * (1.0 + kRadiusSlack);
  const std::size_t P = static_cast<std::size_t>(o.poses_per_robot);
  std::map<Cell, std::vector<std::size_t>> buckets;
  auto bucket_of = [r](const Vector& p) {
    return Cell{static_cast<long>(std::floor(p(0) / r)), static_cast<long>(std::floor(p(1) / r)),
                static_cast<long>(std::floor(p(2) / r))};
  };
  for (std::size_t i = 0; i < truth.size(); ++i) buckets[bucket_of(truth[i].t)].push_back(i);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const Cell b = bucket_of(truth[i].t);
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dz = -1; dz <= 1; ++dz) {
          auto it = buckets.find(Cell{b[0] + dx, b[1] + dy, b[2] + dz});
          if (it == buckets.end()) continue;
          for (std::size_t j : it->second) {
            if (j <= i) continue;
            if (i / P == j / P && j == i + 1) continue;  // odometry edge
            if ((truth[i].t - truth[j].t).norm() <= r_test) pairs.emplace_back(i, j);
          }
        }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

/// True when w is a weight (or an information entry derived from one) that the g2o reader accepts.
bool InG2oWeightRange(double w) { return w >= kG2oMinWeight && w <= kG2oMaxWeight && w <= kG2oMaxMagnitude; }

}  // namespace

bool SimulationOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  if (robots < 1 || robots > kMaxRobots) {
    why << "robots must be in [1, " << kMaxRobots << "] (one symbol letter each), got " << robots;
  } else if (poses_per_robot < 2) {
    why << "poses_per_robot must be at least 2, got " << poses_per_robot;
  } else if (!(grid_spacing > 0.0) || !std::isfinite(grid_spacing)) {
    why << "grid_spacing must be positive, got " << grid_spacing;
  } else if (row_length < 1 || rows_per_layer < 1) {
    why << "row_length and rows_per_layer must be at least 1, got " << row_length << " and " << rows_per_layer;
  } else if (robots > 1 && poses_per_robot < row_length) {
    why << "poses_per_robot (" << poses_per_robot << ") must be at least row_length (" << row_length
        << ") with several robots, or neighbouring trajectories never meet";
  } else if (!(loop_closure_probability >= 0.0 && loop_closure_probability <= 1.0)) {
    why << "loop_closure_probability must be in [0, 1], got " << loop_closure_probability;
  } else if (!(loop_closure_radius >= grid_spacing) || !std::isfinite(loop_closure_radius)) {
    why << "loop_closure_radius must be finite and at least grid_spacing (" << grid_spacing
        << " m), else no loop closure exists; got " << loop_closure_radius;
  } else if (!(rotation_noise_deg > 0.0 && rotation_noise_deg <= kMaxRotationNoiseDeg)) {
    why << "rotation_noise_deg must be in (0, " << kMaxRotationNoiseDeg << "], got " << rotation_noise_deg;
  } else if (!(translation_noise_m > 0.0) || !std::isfinite(translation_noise_m)) {
    why << "translation_noise_m must be positive, got " << translation_noise_m;
  } else if (!InG2oWeightRange(2.0 * LangevinConcentration(rotation_noise_deg * kDegToRad))) {
    // The weights must be ones the g2o reader accepts back from graph.g2o (3D: the written
    // rotation information is 2 kappa I), and a denormal or infinite kappa breaks the sampler.
    why << "rotation_noise_deg gives a rotation weight kappa outside what a g2o file can hold, got "
        << rotation_noise_deg;
  } else if (!InG2oWeightRange(1.0 / (translation_noise_m * translation_noise_m))) {
    why << "translation_noise_m gives a translation weight tau outside what a g2o file can hold, got "
        << translation_noise_m;
  } else {
    return true;
  }
  if (error != nullptr) *error = why.str();
  return false;
}

std::ostream& operator<<(std::ostream& out, const SimulationOptions& o) {
  out << "robots = " << o.robots << '\n'
      << "poses_per_robot = " << o.poses_per_robot << '\n'
      << "grid_spacing = " << o.grid_spacing << '\n'
      << "row_length = " << o.row_length << '\n'
      << "rows_per_layer = " << o.rows_per_layer << '\n'
      << "loop_closure_probability = " << o.loop_closure_probability << '\n'
      << "loop_closure_radius = " << o.loop_closure_radius << '\n'
      << "rotation_noise_deg = " << o.rotation_noise_deg << '\n'
      << "translation_noise_m = " << o.translation_noise_m << '\n'
      << "ensure_connected = " << (o.ensure_connected ? "true" : "false") << '\n'
      << "seed = " << o.seed << '\n';
  return out;
}

double LangevinConcentration(double sigma_rad) { return 1.0 / (2.0 * sigma_rad * sigma_rad); }

Matrix SampleIsotropicLangevin(double kappa, std::mt19937_64& rng) {
  ASAPP_CHECK(kappa > 0.0 && std::isfinite(kappa)) << "Langevin concentration must be positive, got " << kappa;
  const double c = 4.0 * kappa / (kPi * kPi);
  const double proposal_std = 1.0 / std::sqrt(2.0 * c);
  for (;;) {
    Eigen::Vector3d w;
    for (int a = 0; a < 3; ++a) w(a) = proposal_std * StandardNormal(rng);
    const double theta = w.norm();
    if (theta > kPi || theta == 0.0) continue;
    const double half_sin = std::sin(0.5 * theta);
    const double one_minus_cos = 2.0 * half_sin * half_sin;  // 1 - cos(theta), accurate for small theta
    const double accept =
        (2.0 * one_minus_cos / (theta * theta)) * std::exp(c * theta * theta - 2.0 * kappa * one_minus_cos);
    if (Uniform01(rng) < accept) {
      const Eigen::Matrix3d R = Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
      return Matrix(R);
    }
  }
}

SimulatedScenario SimulateScenario(const SimulationOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) throw InvalidInput("invalid simulation options: " + error);
  const std::size_t N = static_cast<std::size_t>(o.robots), P = static_cast<std::size_t>(o.poses_per_robot);
  std::mt19937_64 rng(o.seed);

  SimulatedScenario s;
  std::vector<std::uint64_t> ids;
  ids.reserve(N * P);
  s.ground_truth.reserve(N * P);
  for (std::size_t r = 0; r < N; ++r) {
    const Poses robot = RobotTrajectory(o, static_cast<long>(r) * o.row_length);
    s.ground_truth.insert(s.ground_truth.end(), robot.begin(), robot.end());
    for (std::size_t k = 0; k < P; ++k) ids.push_back(MakeSymbolKey(static_cast<char>('a' + r), k));
  }

  // Edge list (pairs of indices): odometry, then the loop closures that survive the coin flips.
  std::vector<std::pair<std::size_t, std::size_t>> edges;
  for (std::size_t r = 0; r < N; ++r)
    for (std::size_t k = 0; k + 1 < P; ++k) edges.emplace_back(r * P + k, r * P + k + 1);
  s.odometry_edges = edges.size();
  const auto candidates = LoopClosureCandidates(o, s.ground_truth);
  std::vector<bool> kept(candidates.size());
  for (std::size_t c = 0; c < candidates.size(); ++c) kept[c] = Uniform01(rng) < o.loop_closure_probability;
  if (o.ensure_connected) {
    for (std::size_t r = 0; r + 1 < N; ++r) {  // robots r and r+1 must share a kept closure
      bool linked = false;
      std::size_t first = candidates.size();
      for (std::size_t c = 0; c < candidates.size() && !linked; ++c) {
        if (candidates[c].first / P != r || candidates[c].second / P != r + 1) continue;
        if (kept[c]) linked = true;
        if (first == candidates.size()) first = c;
      }
      if (!linked && first < candidates.size()) {
        kept[first] = true;
        ++s.forced_loop_closures;
      }
    }
  }
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (!kept[c]) continue;
    edges.push_back(candidates[c]);
    if (candidates[c].first / P == candidates[c].second / P) {
      ++s.intra_robot_loop_closures;
    } else {
      ++s.inter_robot_loop_closures;
    }
  }

  // Noisy measurements of the true relative poses, in edge order.
  const double kappa = LangevinConcentration(o.rotation_noise_deg * kDegToRad);
  const double tau = 1.0 / (o.translation_noise_m * o.translation_noise_m);
  Measurements measurements;
  measurements.reserve(edges.size());
  for (const auto& [i, j] : edges) {
    const Pose T_ij = s.ground_truth[i].Inverse() * s.ground_truth[j];
    RelativeMeasurement m;
    m.i = i;
    m.j = j;
    m.R = T_ij.R * SampleIsotropicLangevin(kappa, rng);
    m.t = T_ij.t;
    for (int a = 0; a < 3; ++a) m.t(a) += o.translation_noise_m * StandardNormal(rng);
    m.kappa = kappa;
    m.tau = tau;
    measurements.push_back(std::move(m));
  }
  s.graph = PoseGraph(3, std::move(ids), std::move(measurements));
  ASAPP_CHECK(!o.ensure_connected || s.graph.NumConnectedComponents() == 1)
      << "simulated graph is disconnected despite ensure_connected";
  return s;
}

}  // namespace asapp
