// The message validators of common/dds (convert.hpp), one place for every service: each test
// starts from a valid message, breaks one field and checks that exactly that is rejected with a
// reason (and that the valid message passes, so a validator that rejects everything fails).
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/common/wire_time.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace trustfly::dds {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

trustfly_msgs::msg::OperatorInput validInput() {
  trustfly_msgs::msg::OperatorInput m;
  m.stamp(timeToMsg(1.25));
  m.sequence_number(25);
  m.source(trustfly_msgs::msg::OperatorInput_Constants::SOURCE_SYNTHETIC);
  m.forward_velocity_mps(1.5);
  m.yaw_rate_radps(-0.5);
  m.vertical_velocity_mps(0.25);
  return m;
}

TEST(Validators, OperatorInputRejectsNonFiniteAndOutOfRangeCommands) {
  // GIVEN the default limits (v_x in [0, 2], |w| <= 1, |v_z| <= 0.75)
  const OperatorInputLimits limits;
  std::string why;
  EXPECT_TRUE(validateOperatorInput(validInput(), limits, &why)) << why;
  // THEN the limits themselves are accepted, anything beyond or non-finite is not
  auto with = [&](double vx, double w, double vz) {
    auto m = validInput();
    m.forward_velocity_mps(vx);
    m.yaw_rate_radps(w);
    m.vertical_velocity_mps(vz);
    why.clear();
    const bool ok = validateOperatorInput(m, limits, &why);
    EXPECT_EQ(ok, why.empty());
    return ok;
  };
  EXPECT_TRUE(with(2.0, 1.0, -0.75));
  EXPECT_TRUE(with(0.0, -1.0, 0.75));
  EXPECT_FALSE(with(kNaN, 0.0, 0.0));
  EXPECT_NE(why.find("non-finite"), std::string::npos) << why;
  EXPECT_FALSE(with(0.5, kInf, 0.0));
  EXPECT_FALSE(with(0.5, 0.0, -kInf));
  EXPECT_FALSE(with(2.01, 0.0, 0.0));
  EXPECT_NE(why.find("forward_velocity_mps"), std::string::npos) << why;
  EXPECT_FALSE(with(-0.1, 0.0, 0.0));
  EXPECT_FALSE(with(1.0, 1.5, 0.0));
  EXPECT_NE(why.find("yaw_rate_radps"), std::string::npos) << why;
  EXPECT_FALSE(with(1.0, 0.0, 0.8));
  EXPECT_NE(why.find("vertical_velocity_mps"), std::string::npos) << why;
  EXPECT_FALSE(with(1e308, 0.0, 0.0));

  // A wider forward limit (the planner's max_operator_velocity_mps) is honoured.
  OperatorInputLimits wide;
  wide.max_forward_mps = 3.0;
  auto fast = validInput();
  fast.forward_velocity_mps(2.8);
  EXPECT_FALSE(validateOperatorInput(fast, limits, nullptr));
  EXPECT_TRUE(validateOperatorInput(fast, wide, nullptr));

  auto bad_source = validInput();
  bad_source.source(7);
  EXPECT_FALSE(validateOperatorInput(bad_source, limits, &why));
  EXPECT_NE(why.find("source"), std::string::npos);
  auto bad_stamp = validInput();
  bad_stamp.stamp().nanosec(1000000000u);
  EXPECT_FALSE(validateOperatorInput(bad_stamp, limits, &why));
  EXPECT_NE(why.find("stamp"), std::string::npos);
}

trustfly_msgs::msg::TrustState validTrust(std::size_t since_update) {
  trustfly_msgs::msg::TrustState m;
  m.stamp(timeToMsg(2.0));
  m.sequence_number(40);
  m.trust(0.8);
  m.safety(0.9);
  m.visibility(0.7);
  m.performance_safety(0.85);
  m.performance_visibility(0.6);
  m.performance(0.72);
  m.capability(0.9);
  m.alpha_star(0.5);
  for (std::size_t i = 0; i < since_update; ++i) {
    m.safety_since_update().push_back(0.9);
    m.visibility_since_update().push_back(0.7);
  }
  return m;
}

TEST(Validators, TrustStateRejectsNonFiniteFieldsAndInconsistentWindows) {
  std::string why;
  EXPECT_TRUE(validateTrustState(validTrust(20), 20, &why)) << why;
  // Longer than the consumer's window
  EXPECT_FALSE(validateTrustState(validTrust(21), 20, &why));
  EXPECT_NE(why.find("window"), std::string::npos) << why;
  // Sequences of different lengths
  auto uneven = validTrust(5);
  uneven.visibility_since_update().pop_back();
  EXPECT_FALSE(validateTrustState(uneven, 20, &why));
  EXPECT_NE(why.find("differ"), std::string::npos) << why;
  // A non-finite scalar, one per field
  for (int field = 0; field < 8; ++field) {
    auto m = validTrust(3);
    switch (field) {
      case 0: m.trust(kNaN); break;
      case 1: m.safety(kInf); break;
      case 2: m.visibility(kNaN); break;
      case 3: m.performance_safety(kNaN); break;
      case 4: m.performance_visibility(-kInf); break;
      case 5: m.performance(kNaN); break;
      case 6: m.capability(kNaN); break;
      default: m.alpha_star(kNaN); break;
    }
    EXPECT_FALSE(validateTrustState(m, 20, nullptr)) << "field " << field;
  }
  // A non-finite window sample
  auto sample = validTrust(3);
  sample.visibility_since_update()[1] = kNaN;
  EXPECT_FALSE(validateTrustState(sample, 20, &why));
  EXPECT_NE(why.find("_since_update"), std::string::npos) << why;
}

// LocalEsdf is 2 MiB: on the heap.
std::unique_ptr<trustfly_msgs::msg::LocalEsdf> validEsdf() {
  auto m = std::make_unique<trustfly_msgs::msg::LocalEsdf>();
  m->origin_x_m(-3.0);
  m->origin_y_m(-3.0);
  m->origin_z_m(0.0);
  m->resolution_m(0.1);
  m->stamp(timeToMsg(3.0));
  m->sequence_number(60);
  m->size_x(64);
  m->size_y(64);
  m->size_z(16);
  m->distance_m().fill(1.0f);
  return m;
}

TEST(Validators, LocalEsdfRejectsInconsistentDimensionsAndNonFiniteValues) {
  std::string why;
  auto m = validEsdf();
  ASSERT_TRUE(validateLocalEsdf(*m, &why)) << why;
  // The full capacity is fine, one more voxel is not (and sizes whose product overflows 32 or 64
  // bits are caught before they are multiplied out).
  m->size_x(128);
  m->size_y(128);
  m->size_z(32);
  EXPECT_TRUE(validateLocalEsdf(*m, &why)) << why;
  m->size_z(33);
  EXPECT_FALSE(validateLocalEsdf(*m, &why));
  EXPECT_NE(why.find("CAPACITY"), std::string::npos) << why;
  m->size_x(0xffffffffu);
  m->size_y(0xffffffffu);
  m->size_z(0xffffffffu);
  EXPECT_FALSE(validateLocalEsdf(*m, nullptr));
  m->size_x(65536);
  m->size_y(65536);
  m->size_z(2);  // 2^33 voxels: wraps to 0 in 32 bits
  EXPECT_FALSE(validateLocalEsdf(*m, nullptr));
  m = validEsdf();
  m->size_y(1);
  EXPECT_FALSE(validateLocalEsdf(*m, &why));
  EXPECT_NE(why.find("below 2"), std::string::npos) << why;
  m = validEsdf();
  m->origin_y_m(kNaN);
  EXPECT_FALSE(validateLocalEsdf(*m, &why));
  EXPECT_NE(why.find("origin"), std::string::npos) << why;
  for (double r : {0.0, -0.1, kInf, kNaN}) {
    m = validEsdf();
    m->resolution_m(r);
    EXPECT_FALSE(validateLocalEsdf(*m, &why)) << r;
    EXPECT_NE(why.find("resolution"), std::string::npos) << why;
  }
  m = validEsdf();
  m->stamp().nanosec(1500000000u);
  EXPECT_FALSE(validateLocalEsdf(*m, &why));
  // A NaN in the last used voxel is found; one just beyond the used window does not matter.
  m = validEsdf();
  const std::size_t used = 64u * 64u * 16u;
  m->distance_m()[used] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(validateLocalEsdf(*m, &why)) << why;
  m->distance_m()[used - 1] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(validateLocalEsdf(*m, &why));
  EXPECT_NE(why.find("distance"), std::string::npos) << why;
}

TEST(Validators, PointCloudRejectsCountsOverCapacityAndBadStamps) {
  auto m = std::make_unique<trustfly_msgs::msg::PointCloud>();
  m->stamp(timeToMsg(0.5));
  m->point_count(trustfly_msgs::msg::PointCloud_Constants::CAPACITY);
  std::string why;
  EXPECT_TRUE(validatePointCloud(*m, &why)) << why;
  m->point_count(trustfly_msgs::msg::PointCloud_Constants::CAPACITY + 1);
  EXPECT_FALSE(validatePointCloud(*m, &why));
  EXPECT_NE(why.find("exceeds the capacity"), std::string::npos) << why;
  m->point_count(0xffffffffu);
  EXPECT_FALSE(validatePointCloud(*m, nullptr));
  m->point_count(10);
  m->stamp().nanosec(1000000000u);
  EXPECT_FALSE(validatePointCloud(*m, &why));
  EXPECT_NE(why.find("stamp"), std::string::npos) << why;
}

TEST(Validators, PlannerStatusRejectsUnknownResultsAndNonFiniteFields) {
  trustfly_msgs::msg::PlannerStatus s;
  s.stamp(timeToMsg(1.0));
  s.result(trustfly_msgs::msg::PlannerStatus_Constants::RESULT_OK);
  s.total_ms(3.0);
  s.trust_used(0.9);
  std::string why;
  EXPECT_TRUE(validatePlannerStatus(s, &why)) << why;
  auto broken = s;
  broken.result(99);
  EXPECT_FALSE(validatePlannerStatus(broken, &why));
  EXPECT_NE(why.find("result"), std::string::npos);
  broken = s;
  broken.lambda_o(kNaN);
  EXPECT_FALSE(validatePlannerStatus(broken, &why));
  broken = s;
  broken.total_ms(-1.0);
  EXPECT_FALSE(validatePlannerStatus(broken, &why));
  EXPECT_NE(why.find("negative"), std::string::npos);
  // The diagnostics: a NaN trust spread means "not computed" and is valid, an infinite one is
  // not; the safety distance is finite; J_o is active in at most every optimiser sample.
  auto diagnostics = s;
  diagnostics.safety_distance_m(0.8);
  diagnostics.trust_spread(kNaN);
  diagnostics.optimizer_samples(40);
  diagnostics.obstacle_active_samples(40);
  EXPECT_TRUE(validatePlannerStatus(diagnostics, &why)) << why;
  broken = diagnostics;
  broken.trust_spread(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(validatePlannerStatus(broken, &why));
  EXPECT_NE(why.find("trust_spread"), std::string::npos) << why;
  broken = diagnostics;
  broken.safety_distance_m(kNaN);
  EXPECT_FALSE(validatePlannerStatus(broken, &why));
  broken = diagnostics;
  broken.obstacle_active_samples(41);
  EXPECT_FALSE(validatePlannerStatus(broken, &why));
  EXPECT_NE(why.find("obstacle_active_samples"), std::string::npos) << why;
}

trustfly_msgs::msg::Trajectory validTrajectoryMsg() {
  std::vector<PolynomialPiece> pieces(2);
  for (auto& p : pieces) {
    p.duration_s = 0.5;
    p.coeffs_W(0, 0) = 1.0;
  }
  trustfly_msgs::msg::Trajectory m;
  toMsg(Trajectory(5.0, std::move(pieces)), trustfly_msgs::msg::Trajectory_Constants::KIND_OPTIMISED,
        1, 500, 5.0, &m);
  return m;
}

TEST(Validators, TrajectoryRejectsNonFiniteCoefficientsBadDurationsAndNegativeStarts) {
  Trajectory out;
  std::string why;
  ASSERT_TRUE(fromMsg(validTrajectoryMsg(), &out, &why)) << why;
  EXPECT_EQ(out.pieces().size(), 2u);

  auto m = validTrajectoryMsg();
  m.coefficients()[7] = kNaN;
  EXPECT_FALSE(fromMsg(m, &out, &why));
  EXPECT_NE(why.find("coefficient"), std::string::npos) << why;
  for (double d : {-0.5, 0.0, kInf, kNaN}) {
    m = validTrajectoryMsg();
    m.durations_s()[1] = d;
    EXPECT_FALSE(fromMsg(m, &out, &why)) << d;
    EXPECT_NE(why.find("duration"), std::string::npos) << why;
  }
  for (double t0 : {-1.0, kNaN, -kInf}) {
    m = validTrajectoryMsg();
    m.start_time_s(t0);
    EXPECT_FALSE(fromMsg(m, &out, &why)) << t0;
    EXPECT_NE(why.find("start time"), std::string::npos) << why;
  }
  m = validTrajectoryMsg();
  m.coefficients().pop_back();
  EXPECT_FALSE(fromMsg(m, &out, &why));
  EXPECT_NE(why.find("coefficient count"), std::string::npos) << why;
  m = validTrajectoryMsg();
  m.durations_s().clear();
  m.coefficients().clear();
  EXPECT_FALSE(fromMsg(m, &out, &why));
}

TEST(Validators, VehicleStateRejectsBadStampsNonFiniteFieldsAndNonUnitQuaternions) {
  VehicleStateSample s;
  s.time_s = 1.0;
  trustfly_msgs::msg::VehicleState m;
  toMsg(s, &m);
  VehicleStateSample out;
  std::string why;
  EXPECT_TRUE(fromMsg(m, &out, &why)) << why;
  auto broken = m;
  broken.stamp().nanosec(2000000000u);
  EXPECT_FALSE(fromMsg(broken, &out, &why));
  EXPECT_NE(why.find("stamp"), std::string::npos);
  broken = m;
  broken.velocity().y(kInf);
  EXPECT_FALSE(fromMsg(broken, &out, &why));
  broken = m;
  broken.orientation().w(0.5);
  EXPECT_FALSE(fromMsg(broken, &out, &why));
  EXPECT_NE(why.find("quaternion"), std::string::npos);
}

TEST(WireConversions, StampsReadBackAsWireTimeAndEverythingElseExactly) {
  // The batch mission relies on this (docs/loop.md, "Batch and distributed"): the stamp is the
  // one lossy conversion, and wireTime() is exactly what a reader gets back.
  int inexact = 0;
  for (std::uint64_t n = 0; n <= 360000; ++n) {  // every 10 ms state tick of an hour
    const double t = static_cast<double>(n) * 0.01;
    const double back = timeFromMsg(timeToMsg(t));
    ASSERT_EQ(back, wireTime(t)) << "t = " << t;
    ASSERT_NEAR(back, t, 1e-9);
    if (back != t) ++inexact;
  }
  EXPECT_GT(inexact, 0);  // the split does change some stamps (why batch must apply it)
  const auto carried = timeToMsg(1.9999999999);
  EXPECT_EQ(carried.sec(), 2);
  EXPECT_EQ(carried.nanosec(), 0u);

  VehicleStateSample s;
  s.time_s = 0.07 + 0.58;  // 0.65 from a running sum, not the nearest double to 0.65
  s.sequence = 65;
  s.position_W = {1.0 / 3.0, -2.0 / 7.0, 1.1};
  s.velocity_W = {0.1, std::sqrt(2.0), -1e-17};
  s.acceleration_W = {3.3, -0.0, 1e300};
  s.attitude_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  s.body_rates_B = {0.01, -0.02, 0.7};
  s.yaw_rad = -3.1;
  s.collision_count = 2;
  s.failsafe_hover = true;
  trustfly_msgs::msg::VehicleState m;
  toMsg(s, &m);
  VehicleStateSample out;
  std::string why;
  ASSERT_TRUE(fromMsg(m, &out, &why)) << why;
  EXPECT_EQ(out.time_s, wireTime(s.time_s));
  EXPECT_EQ(out.sequence, s.sequence);
  EXPECT_EQ(out.position_W, s.position_W);
  EXPECT_EQ(out.velocity_W, s.velocity_W);
  EXPECT_EQ(out.acceleration_W, s.acceleration_W);
  EXPECT_EQ(out.attitude_WB.coeffs(), s.attitude_WB.coeffs());
  EXPECT_EQ(out.body_rates_B, s.body_rates_B);
  EXPECT_EQ(out.yaw_rad, s.yaw_rad);
  EXPECT_EQ(out.collision_count, s.collision_count);
  EXPECT_EQ(out.failsafe_hover, s.failsafe_hover);
}

TEST(Validators, UndecodablePayloadsAreDroppedNotThrown) {
  // GIVEN a payload whose encapsulation byte is no CDR kind (fuzz_messages found that the
  // generated type support throws BadParamException for it, into the reader's take())
  eprosima::fastrtps::rtps::SerializedPayload_t payload(64);
  std::memset(payload.data, 0, 64);
  payload.data[1] = 0x04;
  payload.length = 64;
  trustfly_msgs::msg::OperatorInput m;
  trustfly_msgs::msg::OperatorInputPubSubType generated;
  EXPECT_ANY_THROW(generated.deserialize(&payload, &m));
  // THEN the type support every Writer / Reader registers drops it
  CheckedType<trustfly_msgs::msg::OperatorInputPubSubType> checked;
  EXPECT_FALSE(checked.deserialize(&payload, &m));
  // AND a truncated payload is dropped as before, a valid one still decodes
  payload.data[1] = 0x01;  // CDR little endian
  payload.length = 6;
  EXPECT_FALSE(checked.deserialize(&payload, &m));
  trustfly_msgs::msg::OperatorInput sent = validInput();
  eprosima::fastrtps::rtps::SerializedPayload_t good(checked.getSerializedSizeProvider(&sent)());
  ASSERT_TRUE(checked.serialize(&sent, &good));
  ASSERT_TRUE(checked.deserialize(&good, &m));
  EXPECT_EQ(m.forward_velocity_mps(), 1.5);
  EXPECT_EQ(m.sequence_number(), 25u);
}

}  // namespace
}  // namespace trustfly::dds
