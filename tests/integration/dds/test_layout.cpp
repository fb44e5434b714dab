// Plain types travel zero-copy: their C++ layout must equal their CDR layout, or filling a
// loaned sample overruns (PLATFORM.md: is_plain() checks member kinds, not memory layout).
#include "trustfly_msgs/msg/LocalEsdf.h"
#include "trustfly_msgs/msg/LocalEsdfPubSubTypes.h"
#include "trustfly_msgs/msg/PointCloud.h"
#include "trustfly_msgs/msg/PointCloudPubSubTypes.h"

#include <gtest/gtest.h>

#include <cstddef>

namespace {

using trustfly_msgs::msg::LocalEsdf;
using trustfly_msgs::msg::PointCloud;

// The build fails on a padding bug, before any test runs.
static_assert(sizeof(LocalEsdf) == 4 * 8 + 8 + 8 + 4 * 4 + 524288 * 4, "LocalEsdf has padding");
static_assert(sizeof(PointCloud) == 7 * 8 + 8 + 8 + 2 * 4 + 98304 * 4, "PointCloud has padding");

template <typename T, typename PubSub>
void expectPlainLayout() {
  PubSub type;
  EXPECT_TRUE(type.is_plain()) << type.getName();
  EXPECT_TRUE(type.is_bounded()) << type.getName();
  EXPECT_FALSE(type.m_isGetKeyDefined) << type.getName() << " must be un-keyed for data sharing";
  // GIVEN the CDR size the type support serialises (without the 4-byte encapsulation)
  // THEN it equals the in-memory size, so the loaned sample is the wire sample.
  EXPECT_EQ(T::getMaxCdrSerializedSize(0), sizeof(T)) << type.getName();
  EXPECT_EQ(type.m_typeSize, sizeof(T) + 4) << type.getName();
}

TEST(PlainLayout, LocalEsdfSizeEqualsCdrSize) {
  expectPlainLayout<LocalEsdf, trustfly_msgs::msg::LocalEsdfPubSubType>();
  EXPECT_EQ(LocalEsdf().distance_m().size(), trustfly_msgs::msg::LocalEsdf_Constants::CAPACITY);
}

TEST(PlainLayout, PointCloudSizeEqualsCdrSize) {
  expectPlainLayout<PointCloud, trustfly_msgs::msg::PointCloudPubSubType>();
  EXPECT_EQ(PointCloud().points_m().size(), 3u * trustfly_msgs::msg::PointCloud_Constants::CAPACITY);
}

}  // namespace
