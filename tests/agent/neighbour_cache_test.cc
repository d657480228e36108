// NeighbourCache: keeps the newest aligned copy of each neighbour's separators, rejects malformed
// or misattributed messages without touching its state, and never hands out a half-written copy
// while the communication path is writing.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "asapp/agent/neighbour_cache.h"

namespace asapp {
namespace {

constexpr int kDim = 2;
constexpr int kRank = 3;
constexpr Index kBlock = kDim + 1;
constexpr int kMinConcurrentReads = 100000;

// The robot under test needs poses 5 and 6 of robot 1 and pose 9 of robot 2.
const std::vector<std::size_t> kNeighbourPoses = {5, 6, 9};
const std::vector<int> kOwners = {1, 1, 2};
const std::vector<int> kNeighbours = {1, 2};

NeighbourCache MakeCache() { return NeighbourCache(kDim, kRank, kNeighbourPoses, kOwners, kNeighbours); }

/// An aligned message from `robot` about `poses`, every value equal to `fill`.
SeparatorMessage Message(int robot, std::uint64_t sequence, const std::vector<std::uint64_t>& poses, double fill) {
  SeparatorMessage m;
  m.robot = robot;
  m.sequence = sequence;
  m.send_time = 0.5 * static_cast<double>(sequence);
  m.iteration = 10 * sequence;
  m.global_stamp = 100 * sequence;
  m.aligned = true;
  m.d = kDim;
  m.r = kRank;
  m.poses = poses;
  m.values = Matrix::Constant(kRank, kBlock * static_cast<Index>(poses.size()), fill);
  return m;
}

/// The cache's block for slot k (slots follow kNeighbourPoses).
Matrix Block(const NeighbourCache& cache, Index slot) {
  Matrix values;
  cache.Read(&values);
  return values.middleCols(slot * kBlock, kBlock);
}

bool AllEqual(const Matrix& M, double value) { return (M.array() == value).all(); }

TEST(NeighbourCache, StartsEmptyAndIncomplete) {
  const NeighbourCache cache = MakeCache();
  Matrix values;
  cache.Read(&values);
  EXPECT_EQ(values.rows(), kRank);
  EXPECT_EQ(values.cols(), kBlock * 3);
  EXPECT_FALSE(cache.Complete());
  EXPECT_FALSE(cache.Entry(1).received);
  EXPECT_FALSE(cache.Entry(2).received);
}

TEST(NeighbourCache, NewestSequenceWinsUnderReordering) {
  NeighbourCache cache = MakeCache();
  EXPECT_EQ(cache.Apply(Message(1, 4, {5, 6}, 4.0)), CacheUpdate::kApplied);
  // Late arrivals of older messages, and a duplicate of the newest carrying other values.
  EXPECT_EQ(cache.Apply(Message(1, 2, {5, 6}, 2.0)), CacheUpdate::kStale);
  EXPECT_EQ(cache.Apply(Message(1, 3, {5, 6}, 3.0)), CacheUpdate::kStale);
  EXPECT_EQ(cache.Apply(Message(1, 4, {5, 6}, 99.0)), CacheUpdate::kStale);
  EXPECT_TRUE(AllEqual(Block(cache, 0), 4.0));
  EXPECT_TRUE(AllEqual(Block(cache, 1), 4.0));
  EXPECT_EQ(cache.Entry(1).sequence, 4u);
  EXPECT_EQ(cache.Entry(1).iteration, 40u);
  EXPECT_EQ(cache.Entry(1).global_stamp, 400u);
  EXPECT_DOUBLE_EQ(cache.Entry(1).send_time, 2.0);

  EXPECT_EQ(cache.Apply(Message(1, 7, {5, 6}, 7.0)), CacheUpdate::kApplied);
  EXPECT_TRUE(AllEqual(Block(cache, 0), 7.0));
  EXPECT_EQ(cache.Entry(1).sequence, 7u);
  // Robot 2's slot is untouched by robot 1's traffic.
  EXPECT_TRUE(AllEqual(Block(cache, 2), 0.0));
  EXPECT_FALSE(cache.Entry(2).received);
}

TEST(NeighbourCache, SequencesAreCountedPerNeighbour) {
  NeighbourCache cache = MakeCache();
  EXPECT_EQ(cache.Apply(Message(1, 50, {5, 6}, 1.0)), CacheUpdate::kApplied);
  // Robot 2's first message has a much smaller sequence number: still new for robot 2.
  EXPECT_EQ(cache.Apply(Message(2, 1, {9}, 2.0)), CacheUpdate::kApplied);
  EXPECT_TRUE(AllEqual(Block(cache, 2), 2.0));
}

TEST(NeighbourCache, IgnoresMessagesFromNonNeighbours) {
  NeighbourCache cache = MakeCache();
  for (int robot : {0, 3, -1}) {
    SCOPED_TRACE("sender " + std::to_string(robot));
    EXPECT_EQ(cache.Apply(Message(robot, 1, {5, 6}, 1.0)), CacheUpdate::kNotANeighbour);
  }
  EXPECT_TRUE(AllEqual(Block(cache, 0), 0.0));
  EXPECT_FALSE(cache.Entry(1).received);
}

TEST(NeighbourCache, RejectsInvalidMessagesWithoutWritingAnything) {
  struct Case {
    std::string name;
    SeparatorMessage message;
  };
  std::vector<Case> cases;
  const auto base = [] { return Message(1, 9, {5, 6}, 1.0); };
  {
    SeparatorMessage m = base();
    m.d = 3;
    cases.push_back({"wrong d", m});
  }
  {
    SeparatorMessage m = base();
    m.r = 4;
    cases.push_back({"wrong r", m});
  }
  {
    SeparatorMessage m = base();
    m.values = Matrix::Constant(kRank + 1, 2 * kBlock, 1.0);
    cases.push_back({"wrong row count", m});
  }
  {
    SeparatorMessage m = base();
    m.values = Matrix::Constant(kRank, 2 * kBlock - 1, 1.0);
    cases.push_back({"one column short", m});
  }
  {
    SeparatorMessage m = base();
    m.values = Matrix::Constant(kRank, 3 * kBlock, 1.0);
    cases.push_back({"one block more than ids", m});
  }
  {
    SeparatorMessage m = base();
    m.values(1, 4) = std::numeric_limits<double>::quiet_NaN();
    cases.push_back({"NaN value", m});
  }
  {
    SeparatorMessage m = base();
    m.values(2, 0) = std::numeric_limits<double>::infinity();
    cases.push_back({"+Inf value", m});
  }
  {
    SeparatorMessage m = base();
    m.values(0, 5) = -std::numeric_limits<double>::infinity();
    cases.push_back({"-Inf value", m});
  }
  {
    SeparatorMessage m = Message(1, 9, {5, 9}, 1.0);  // pose 9 belongs to robot 2
    cases.push_back({"pose claimed by the wrong owner", m});
  }
  {
    SeparatorMessage m = Message(2, 9, {9, 6}, 1.0);  // pose 6 belongs to robot 1
    cases.push_back({"second pose claimed by the wrong owner", m});
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    NeighbourCache cache = MakeCache();
    EXPECT_EQ(cache.Apply(c.message), CacheUpdate::kInvalid);
    Matrix values;
    cache.Read(&values);
    EXPECT_TRUE(AllEqual(values, 0.0)) << "an invalid message wrote values";
    EXPECT_FALSE(cache.Entry(1).received);
    EXPECT_FALSE(cache.Entry(2).received);
    EXPECT_FALSE(cache.Complete());
    // The rejected message's sequence must not block a later valid one with a lower sequence.
    EXPECT_EQ(cache.Apply(Message(1, 1, {5, 6}, 3.0)), CacheUpdate::kApplied);
    EXPECT_TRUE(AllEqual(Block(cache, 0), 3.0));
  }
}

TEST(NeighbourCache, InvalidMessageLeavesAnEarlierCopyIntact) {
  NeighbourCache cache = MakeCache();
  ASSERT_EQ(cache.Apply(Message(1, 1, {5, 6}, 1.0)), CacheUpdate::kApplied);
  SeparatorMessage bad = Message(1, 2, {5, 6}, 2.0);
  bad.values(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(cache.Apply(bad), CacheUpdate::kInvalid);
  EXPECT_TRUE(AllEqual(Block(cache, 0), 1.0));
  EXPECT_TRUE(AllEqual(Block(cache, 1), 1.0));
  EXPECT_EQ(cache.Entry(1).sequence, 1u);
}

TEST(NeighbourCache, CompleteOnlyOnceEveryNeighbourPoseHasAValue) {
  NeighbourCache cache = MakeCache();
  EXPECT_EQ(cache.Apply(Message(1, 1, {5}, 1.0)), CacheUpdate::kApplied);
  EXPECT_FALSE(cache.Complete()) << "pose 6 and 9 still missing";
  EXPECT_EQ(cache.Apply(Message(2, 1, {9}, 2.0)), CacheUpdate::kApplied);
  EXPECT_FALSE(cache.Complete()) << "pose 6 still missing";
  // A newer message of robot 1 that repeats pose 5 does not complete the cache either.
  EXPECT_EQ(cache.Apply(Message(1, 2, {5}, 3.0)), CacheUpdate::kApplied);
  EXPECT_FALSE(cache.Complete());
  EXPECT_EQ(cache.Apply(Message(1, 3, {6}, 4.0)), CacheUpdate::kApplied);
  EXPECT_TRUE(cache.Complete());
  EXPECT_TRUE(AllEqual(Block(cache, 0), 3.0)) << "pose 5 keeps its last value";
  EXPECT_TRUE(AllEqual(Block(cache, 1), 4.0));
}

TEST(NeighbourCache, SkipsPosesItDoesNotNeed) {
  NeighbourCache cache = MakeCache();
  // Robot 1 publishes all its separators; this robot needs only 5 and 6 (7 is for someone else).
  SeparatorMessage m = Message(1, 1, {5, 7, 6}, 0.0);
  m.values.middleCols(0, kBlock).setConstant(5.0);
  m.values.middleCols(kBlock, kBlock).setConstant(7.0);
  m.values.middleCols(2 * kBlock, kBlock).setConstant(6.0);
  EXPECT_EQ(cache.Apply(m), CacheUpdate::kApplied);
  EXPECT_TRUE(AllEqual(Block(cache, 0), 5.0));
  EXPECT_TRUE(AllEqual(Block(cache, 1), 6.0));
}

TEST(NeighbourCache, DoesNotApplyUnalignedMessages) {
  NeighbourCache cache = MakeCache();
  SeparatorMessage m = Message(1, 5, {5, 6}, 1.0);
  m.aligned = false;
  EXPECT_NE(cache.Apply(m), CacheUpdate::kApplied);
  EXPECT_TRUE(AllEqual(Block(cache, 0), 0.0));
  EXPECT_FALSE(cache.Entry(1).received);
  EXPECT_FALSE(cache.Complete());
  // Its sequence number was not taken either: the first aligned message applies.
  EXPECT_EQ(cache.Apply(Message(1, 1, {5, 6}, 2.0)), CacheUpdate::kApplied);
  EXPECT_TRUE(AllEqual(Block(cache, 0), 2.0));
}

TEST(NeighbourCache, ReadReturnsTheEntriesInNeighbourOrder) {
  NeighbourCache cache = MakeCache();
  ASSERT_EQ(cache.Apply(Message(2, 3, {9}, 1.0)), CacheUpdate::kApplied);
  Matrix values;
  std::vector<NeighbourEntry> entries;
  cache.Read(&values, &entries);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_FALSE(entries[0].received);
  EXPECT_TRUE(entries[1].received);
  EXPECT_EQ(entries[1].sequence, 3u);
}

// One writer applies messages whose every value is the message's sequence number; a reader checks
// that each read holds one message only (all values equal, and equal to the entry's sequence) and
// that sequences never go backwards. A read "overlapped" a write when some Apply had started but
// not finished while the read ran; without such overlaps the test would prove nothing.
TEST(NeighbourCache, ConcurrentReadsAreNeverTorn) {
  constexpr int kPoses = 60;
  constexpr int kConcurrentDim = 3;
  constexpr int kConcurrentRank = 5;
  constexpr Index b = kConcurrentDim + 1;
  std::vector<std::size_t> poses;
  std::vector<std::uint64_t> ids;
  for (int k = 0; k < kPoses; ++k) {
    poses.push_back(static_cast<std::size_t>(100 + k));
    ids.push_back(static_cast<std::uint64_t>(100 + k));
  }
  NeighbourCache cache(kConcurrentDim, kConcurrentRank, poses, std::vector<int>(kPoses, 1), {1});
  SeparatorMessage first;
  first.robot = 1;
  first.d = kConcurrentDim;
  first.r = kConcurrentRank;
  first.poses = ids;
  first.sequence = 1;
  first.values = Matrix::Constant(kConcurrentRank, b * kPoses, 1.0);
  ASSERT_EQ(cache.Apply(first), CacheUpdate::kApplied);

  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> started{1}, finished{1};
  std::thread writer([&] {
    SeparatorMessage m = first;
    for (std::uint64_t seq = 2; !stop.load(); ++seq) {
      m.sequence = seq;
      m.values.setConstant(static_cast<double>(seq));
      started.store(seq);
      const CacheUpdate u = cache.Apply(m);
      finished.store(seq);
      if (u != CacheUpdate::kApplied) ADD_FAILURE() << "message " << seq << " not applied";
    }
  });

  Matrix values;
  std::vector<NeighbourEntry> entries;
  long torn = 0, mismatched = 0, backwards = 0, overlapped = 0;
  double previous = 0.0;
  for (int k = 0; k < kMinConcurrentReads; ++k) {
    const std::uint64_t finished_before = finished.load();
    cache.Read(&values, &entries);
    const std::uint64_t started_after = started.load();
    if (started_after > finished_before) ++overlapped;
    const double v = values(0, 0);
    if (!(values.array() == v).all()) ++torn;
    if (static_cast<double>(entries[0].sequence) != v) ++mismatched;
    if (v < previous) ++backwards;
    previous = v;
  }
  stop.store(true);
  writer.join();
  ::testing::Test::RecordProperty("reads", kMinConcurrentReads);
  ::testing::Test::RecordProperty("reads_overlapping_a_write", static_cast<int>(overlapped));
  ::testing::Test::RecordProperty("messages_written", static_cast<int>(finished.load()));
  EXPECT_EQ(torn, 0) << "reads mixing two messages";
  EXPECT_EQ(mismatched, 0) << "reads whose values and entry came from different messages";
  EXPECT_EQ(backwards, 0) << "reads older than an earlier read";
  EXPECT_GT(overlapped, 0) << "no read overlapped a write: the test did not exercise concurrency";
}

}  // namespace
}  // namespace asapp
