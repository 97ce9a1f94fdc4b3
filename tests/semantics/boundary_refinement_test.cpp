#include <gtest/gtest.h>

#include "instamap/semantics/boundary_refinement.hpp"

using namespace instamap;
using namespace instamap::semantics;

TEST(BoundaryRefinement, CandidatesLieStrictlyBetweenTheBounds) {
  const RefinementConfig c;
  EXPECT_FALSE(isBoundaryCandidate(0.40f, c));
  EXPECT_TRUE(isBoundaryCandidate(0.41f, c));
  EXPECT_TRUE(isBoundaryCandidate(0.49f, c));
  EXPECT_FALSE(isBoundaryCandidate(0.50f, c));
}

TEST(BoundaryRefinement, AssignsAfterAFullWindowMeetingBothConditions) {
  const RefinementConfig c;  // n = 10, sigma = 10
  RefineState s;
  for (int k = 0; k < 9; ++k) EXPECT_EQ(refineStep(s, 0.45f, true, c), RefineOutcome::None);
  EXPECT_EQ(s.theta, 9);
  EXPECT_EQ(refineStep(s, 0.45f, true, c), RefineOutcome::Assign);
  EXPECT_EQ(s.theta, 0);
  EXPECT_EQ(s.frames, 0);
}

TEST(BoundaryRefinement, ThetaGrowsOnlyWithBothConditions) {
  const RefinementConfig c;
  RefineState s;
  refineStep(s, 0.45f, false, c);  // (ii) fails: no object pixel nearby
  refineStep(s, 0.40f, true, c);   // (i) fails: not above 0.4
  refineStep(s, 0.41f, true, c);
  EXPECT_EQ(s.theta, 1);
  EXPECT_EQ(s.frames, 3);
}

TEST(BoundaryRefinement, ResetsWhenTheWindowEndsShort) {
  RefinementConfig c;
  c.window = 4;
  c.sigma = 3;
  RefineState s;
  refineStep(s, 0.9f, true, c);
  refineStep(s, 0.9f, false, c);
  refineStep(s, 0.9f, false, c);
  EXPECT_EQ(refineStep(s, 0.9f, true, c), RefineOutcome::Reset);  // theta 2 < 3
  EXPECT_EQ(s.theta, 0);
  refineStep(s, 0.9f, true, c);
  refineStep(s, 0.9f, true, c);
  refineStep(s, 0.9f, false, c);
  EXPECT_EQ(refineStep(s, 0.9f, true, c), RefineOutcome::Assign);  // theta 3 reaches sigma
}

namespace {

/// A one-surfel map with the surfel's centre at pixel (u, v) of an index map.
struct OneSurfel {
  map::SurfelMap map;
  map::RenderedModel index;
  map::PixelSemantics sem;
  OneSurfel(float p_o, int u, int v) {
    map::Surfel s;
    s.p_object = p_o;
    map.add(s);
    index.index = cv::Mat(9, 9, CV_32S, cv::Scalar(-1));
    index.index.at<int>(v, u) = 0;
    sem.p_object = cv::Mat(9, 9, CV_32F, cv::Scalar(0.45));
    sem.instance = cv::Mat::zeros(9, 9, CV_32S);
  }
};

}  // namespace

TEST(BoundaryRefiner, AssignsACandidateToTheClosestInstance) {
  OneSurfel w(0.45f, 4, 4);
  w.sem.instance.at<int>(4, 5) = 7;  // beside the surfel's pixel
  w.sem.instance.at<int>(0, 0) = 9;  // farther away
  BoundaryRefiner r;
  RefinementStats st;
  for (int k = 0; k < 10; ++k) st = r.apply(w.map, w.index, w.sem);
  EXPECT_EQ(st.assigned, 1u);
  EXPECT_EQ(w.map.instance[0], 7);
  EXPECT_EQ(w.map.objectInstance(0), 7);  // belongs to it although p_o < 0.5
  // Once assigned, it is no longer a candidate.
  EXPECT_EQ(r.apply(w.map, w.index, w.sem).candidates, 0u);
}

TEST(BoundaryRefiner, NoObjectPixelBesideItNoAssignment) {
  OneSurfel w(0.45f, 4, 4);
  w.sem.instance.at<int>(4, 7) = 7;  // 3 pixels away: outside the 8-neighbourhood
  BoundaryRefiner r;
  RefinementStats total;
  for (int k = 0; k < 10; ++k) total.reset += r.apply(w.map, w.index, w.sem).reset;
  EXPECT_EQ(total.reset, 1u);
  EXPECT_EQ(w.map.objectInstance(0), 0);
}

TEST(BoundaryRefiner, SurfelsOutsideTheBandAreLeftAlone) {
  OneSurfel w(0.2f, 4, 4);
  w.sem.instance.at<int>(4, 5) = 7;
  BoundaryRefiner r;
  for (int k = 0; k < 12; ++k) EXPECT_EQ(r.apply(w.map, w.index, w.sem).candidates, 0u);
  EXPECT_EQ(w.map.objectInstance(0), 0);
  RefinementConfig off;
  off.enabled = false;
  OneSurfel w2(0.45f, 4, 4);
  w2.sem.instance.at<int>(4, 5) = 7;
  for (int k = 0; k < 12; ++k) BoundaryRefiner(off).apply(w2.map, w2.index, w2.sem);
  EXPECT_EQ(w2.map.objectInstance(0), 0);
}

/// Assignments go in pixel order, and one that finds no object pixel of the
/// frame near it takes the label of the map's object surfels near it,
/// counting those assigned before it in the same frame.
TEST(BoundaryRefiner, ALaterAssignmentSeesTheEarlierOnesOfTheFrame) {
  map::SurfelMap m;
  map::Surfel s;
  s.p_object = 0.45f;
  m.add(s);  // A, at pixel (4, 4)
  m.add(s);  // B, at pixel (10, 4)
  map::RenderedModel index;
  index.index = cv::Mat(9, 40, CV_32S, cv::Scalar(-1));
  index.index.at<int>(4, 4) = 0;
  index.index.at<int>(4, 10) = 1;
  map::PixelSemantics sem;
  sem.p_object = cv::Mat(9, 40, CV_32F, cv::Scalar(0.45));
  sem.instance = cv::Mat::zeros(9, 40, CV_32S);
  sem.instance.at<int>(4, 3) = 7;  // beside A; 7 pixels from B, beyond the assignment radius
  RefinementConfig c;
  c.window = 1;  // a decision every frame
  c.sigma = 0;   // which assigns whatever theta
  const RefinementStats st = BoundaryRefiner(c).apply(m, index, sem);
  EXPECT_EQ(st.candidates, 2u);
  EXPECT_EQ(st.assigned, 2u);
  EXPECT_EQ(m.instance[0], 7);  // from the frame
  EXPECT_EQ(m.instance[1], 7);  // from A, 6 pixels away, assigned just before
}
