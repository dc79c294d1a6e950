// The HTML report names each drawn segment by the report's place of its end waypoint.
#include "report/plan_page.hpp"

#include <gtest/gtest.h>

namespace maam {
namespace {

ExecutedSegment ending_at(const Vec3& p) {
  ExecutedSegment s;
  s.to_mm = p;
  return s;
}

TEST(SegmentPlaces, FollowsThePlannedEndsInOrderAndSkipsUnwrittenOnes) {
  const std::vector<PlacedEnd> ends = {{{0, 0, 0}, 10}, {{1, 0, 0}, 11}, {{1.0001, 0, 0}, 12}, {{2, 0, 0}, 13}, {{3, 0, 0}, 14}};
  // The writer left out end 12 (closer to 11 than its words resolve); a stray segment has no end.
  const std::vector<ExecutedSegment> segments = {ending_at({0, 0, 0}), ending_at({1, 0, 0}), ending_at({2, 0, 0}),
                                                 ending_at({9, 9, 9}), ending_at({3, 0.005, 0})};
  EXPECT_EQ(segment_places(segments, ends), (std::vector<std::size_t>{10, 11, 13, kNoPlace, 14}));
}

TEST(SegmentPlaces, NeverMatchesBackwards) {
  // A path that returns to where it was: the second visit is the later end.
  const std::vector<PlacedEnd> ends = {{{0, 0, 0}, 1}, {{1, 0, 0}, 2}, {{0, 0, 0}, 3}};
  const std::vector<ExecutedSegment> segments = {ending_at({0, 0, 0}), ending_at({1, 0, 0}), ending_at({0, 0, 0})};
  EXPECT_EQ(segment_places(segments, ends), (std::vector<std::size_t>{1, 2, 3}));
}

TEST(TrajectoryEnds, AreEveryPointAfterAPathsFirst) {
  MachineTrajectory t;
  for (std::size_t p = 0; p < 2; ++p) {
    TrajectoryPath path;
    for (std::size_t k = 0; k < 3; ++k) {
      TrajectoryPoint point;
      point.waypoint.id = 10 * p + k;
      point.waypoint.position_mm = Vec3(double(k), double(p), 0);
      path.points.push_back(point);
    }
    t.paths.push_back(path);
  }
  const std::vector<PlacedEnd> ends = trajectory_ends(t);
  ASSERT_EQ(ends.size(), 4u);
  EXPECT_EQ(ends[0].place, 1u);
  EXPECT_EQ(ends[3].place, 12u);
  EXPECT_EQ(ends[3].tip_mm, Vec3(2, 1, 0));
}

}  // namespace
}  // namespace maam
