// The surfel PLY must be readable by PCL (and so by tools built on it).
#include <gtest/gtest.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>

#include "instamap/io/surfel_ply.hpp"
#include "support/test_support.hpp"

using namespace instamap;

TEST(SurfelPly, PclReadsPositionsNormalsColoursAndCustomFields) {
  test::TempDir tmp;
  map::SurfelMap m;
  map::Surfel s;
  s.position = {1.0f, 2.0f, 3.0f};
  s.normal = {0.0f, 0.0f, -1.0f};
  s.colour = {250.0f, 128.0f, 3.0f};
  s.radius = 0.004f;
  s.confidence = 12.5f;
  s.instance = 7;
  s.p_object = 0.45f;
  m.add(s);
  s.position = {-1.0f, 0.5f, 2.0f};
  const auto removed = m.add(s);
  s.position = {0.0f, 0.0f, 1.0f};
  m.add(s);
  m.remove(static_cast<std::size_t>(removed));  // dead slots are not written
  ASSERT_EQ(io::writeSurfelPly(tmp / "map.ply", m), 2u);

  pcl::PointCloud<pcl::PointXYZRGBNormal> cloud;
  ASSERT_EQ(pcl::io::loadPLYFile(( tmp / "map.ply").string(), cloud), 0);
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_FLOAT_EQ(cloud[0].x, 1.0f);
  EXPECT_FLOAT_EQ(cloud[0].z, 3.0f);
  EXPECT_FLOAT_EQ(cloud[0].normal_z, -1.0f);
  EXPECT_EQ(cloud[0].r, 250);
  EXPECT_EQ(cloud[0].g, 128);
  EXPECT_EQ(cloud[0].b, 3);
  EXPECT_FLOAT_EQ(cloud[1].z, 1.0f);

  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::io::loadPLYFile((tmp / "map.ply").string(), blob), 0);
  std::vector<std::string> names;
  for (const auto& f : blob.fields) names.push_back(f.name);
  for (const char* want : {"radius", "confidence", "instance", "p_o"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
}
