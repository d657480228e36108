// PairEdges: the n-th mention of a pose pair names the n-th edge between those poses, per list.
#include "asapp/graph/pair_edges.h"

#include <gtest/gtest.h>

namespace asapp {
namespace {

TEST(PairEdges, TheNthMentionOfAPairNamesItsNthEdge) {
  PairEdges edges;
  edges.Add(0, 1, 10);
  edges.Add(2, 3, 11);
  edges.Add(0, 1, 12);  // a second edge between 0 and 1
  EXPECT_EQ(edges.Nth(0, 1, 0), 10u);
  EXPECT_EQ(edges.Nth(0, 1, 1), 12u);
  EXPECT_FALSE(edges.Nth(0, 1, 2).has_value());
  EXPECT_FALSE(edges.Nth(1, 0, 0).has_value()) << "pairs are directed, as the edges are";
  EXPECT_FALSE(edges.Nth(4, 5, 0).has_value());

  PairEdges::Cursor list(edges);
  EXPECT_EQ(list.Next(0, 1), 10u);
  EXPECT_EQ(list.Next(2, 3), 11u);
  EXPECT_EQ(list.Next(0, 1), 12u);
  EXPECT_FALSE(list.Next(0, 1).has_value()) << "a third mention names nothing";
  PairEdges::Cursor another(edges);  // every list counts from the start
  EXPECT_EQ(another.Next(0, 1), 10u);
}

}  // namespace
}  // namespace asapp
