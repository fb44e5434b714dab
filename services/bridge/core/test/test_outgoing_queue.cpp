// The bounded per-client queue: oldest data frames go first, every drop is counted, the bounds
// on frames and bytes hold after every push.
#include "trustfly/bridge/outgoing_queue.hpp"

#include <gtest/gtest.h>

#include <string>

namespace trustfly::bridge {
namespace {

OutgoingFrame dataFrame(const std::string& s) { return OutgoingFrame{true, true, s}; }
OutgoingFrame controlFrame(const std::string& s) { return OutgoingFrame{false, false, s}; }

TEST(OutgoingQueue, DropsTheOldestDataFramesAndCountsThem) {
  // GIVEN room for 4 frames, one control frame first
  OutgoingQueue q(OutgoingQueueConfig{4, 1u << 20});
  q.push(controlFrame("info"));
  // WHEN 10 data frames arrive and nobody reads
  std::size_t dropped = 0;
  for (int i = 0; i < 10; ++i) dropped += q.push(dataFrame("d" + std::to_string(i)));
  // THEN 7 data frames were dropped, the control frame survives, the newest 3 remain in order
  EXPECT_EQ(dropped, 7u);
  EXPECT_EQ(q.dropped(), 7u);
  EXPECT_EQ(q.droppedData(), 7u);
  EXPECT_EQ(q.droppedControl(), 0u);
  EXPECT_EQ(q.size(), 4u);
  EXPECT_EQ(q.pop()->bytes, "info");
  EXPECT_EQ(q.pop()->bytes, "d7");
  EXPECT_EQ(q.pop()->bytes, "d8");
  EXPECT_EQ(q.pop()->bytes, "d9");
  EXPECT_FALSE(q.pop());
  EXPECT_EQ(q.bytes(), 0u);
}

TEST(OutgoingQueue, ByteBoundHoldsAndControlFramesGoWhenNoDataIsLeft) {
  OutgoingQueue q(OutgoingQueueConfig{100, 10});
  q.push(controlFrame("aaaa"));
  q.push(controlFrame("bbbb"));
  EXPECT_EQ(q.bytes(), 8u);
  // 4 more bytes do not fit: the oldest control frame goes (there is no data frame)
  EXPECT_EQ(q.push(controlFrame("cccc")), 1u);
  EXPECT_EQ(q.droppedControl(), 1u);
  EXPECT_EQ(q.bytes(), 8u);
  EXPECT_EQ(q.pop()->bytes, "bbbb");
  // a frame larger than the whole bound is dropped itself, the queue untouched
  EXPECT_EQ(q.push(dataFrame(std::string(11, 'x'))), 1u);
  EXPECT_EQ(q.size(), 1u);
  EXPECT_EQ(q.dropped(), 2u);
  EXPECT_EQ(q.droppedData(), 1u);
}

TEST(OutgoingQueue, NothingIsDroppedWhileTheReaderKeepsUp) {
  OutgoingQueue q(OutgoingQueueConfig{2, 1u << 20});
  for (int i = 0; i < 1000; ++i) {
    EXPECT_EQ(q.push(dataFrame(std::to_string(i))), 0u);
    EXPECT_EQ(q.pop()->bytes, std::to_string(i));
  }
  EXPECT_EQ(q.dropped(), 0u);
}

}  // namespace
}  // namespace trustfly::bridge
