#include <gtest/gtest.h>

#include "instamap/semantics/instance_table.hpp"

using namespace instamap::semantics;

TEST(InstanceTable, ClassVectorIsTheMeanOfItsObservations) {
  InstanceTable t;
  ASSERT_TRUE(t.setClasses({"background", "cup", "box"}));
  const int id = t.create({0.1, 0.6, 0.3}, 4);
  EXPECT_EQ(id, 1);
  t.observe(id, {0.1, 0.2, 0.7}, 5);
  t.observe(id, {0.1, 0.1, 0.8}, 9);
  const InstanceRecord* r = t.find(id);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->observations, 3);
  EXPECT_NEAR(r->class_probs[0], 0.1, 1e-6);
  EXPECT_NEAR(r->class_probs[1], 0.3, 1e-6);
  EXPECT_NEAR(r->class_probs[2], 0.6, 1e-6);
  EXPECT_EQ(t.argmaxClass(id), 2);  // "box" after averaging, "cup" at first sight
  EXPECT_EQ(r->first_frame, 4);
  EXPECT_EQ(r->last_frame, 9);
}

TEST(InstanceTable, OneVectorPerInstanceForMemory) {
  InstanceTable t;
  t.setClasses({"background", "a", "b", "c"});
  t.create({0.25, 0.25, 0.25, 0.25}, 0);
  t.create({0.25, 0.25, 0.25, 0.25}, 0);
  EXPECT_EQ(t.classProbabilityBytes(), 2u * 4u * sizeof(float));
}

TEST(InstanceTable, RejectsADifferentClassList) {
  InstanceTable t;
  EXPECT_TRUE(t.setClasses({"background", "a"}));
  EXPECT_TRUE(t.setClasses({"background", "a"}));
  EXPECT_FALSE(t.setClasses({"background", "b"}));
  EXPECT_THROW(t.create({1.0}, 0), std::invalid_argument);
}

TEST(InstanceTable, RunningMean) {
  EXPECT_FLOAT_EQ(runningMean(0.0f, 0, 0.8), 0.8f);
  EXPECT_FLOAT_EQ(runningMean(0.5f, 1, 0.0), 0.25f);
  EXPECT_NEAR(runningMean(0.4f, 4, 1.0), 0.52f, 1e-6f);
}
