// libFuzzer target: arbitrary bytes as a received message, through the path a service takes.
// Byte 0 selects the type; the rest is
//   - for the ordinary types (OperatorInput, Trajectory, VehicleState, TrustState, PlannerStatus):
//     a serialised payload (4-byte encapsulation + CDR), deserialised by the type support Fast DDS
//     calls on receipt (dds::CheckedType, endpoint.hpp: a throwing Fast CDR is a dropped sample),
//     then validated (common/dds convert.hpp) and, when valid, converted and used as the services
//     use it (Trajectory evaluated, VehicleState converted);
//   - for the plain zero-copy types (LocalEsdf, PointCloud): the header fields and the data of
//     the sample in the writer's shared memory (data sharing hands any bit pattern to a reader),
//     validated, and a valid LocalEsdf queried through an EsdfView as the planner and trust do.
// Nothing here may crash, hang, leak or trip ASan / UBSan; an exception escaping is a crash.
#include "trustfly/common/esdf_view.hpp"
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <fuzzer/FuzzedDataProvider.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace trustfly {
namespace {

namespace msg = trustfly_msgs::msg;

enum Kind : std::uint8_t {
  kOperatorInput = 0,
  kTrajectory,
  kVehicleState,
  kTrustState,
  kPlannerStatus,
  kLocalEsdf,
  kPointCloud,
  kKinds
};

// The received-sample path: payload bytes -> type support -> message. False = dropped.
template <typename PubSubT>
bool receive(const std::uint8_t* data, std::size_t size, typename PubSubT::type* out) {
  dds::CheckedType<PubSubT> type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  return type.deserialize(&payload, out);
}

volatile double g_sink = 0.0;  // keeps the evaluations from being optimised away

void fuzzOperatorInput(const std::uint8_t* data, std::size_t size) {
  msg::OperatorInput m;
  if (!receive<msg::OperatorInputPubSubType>(data, size, &m)) return;
  dds::OperatorInputLimits limits;
  std::string why;
  if (dds::validateOperatorInput(m, limits, &why)) {
    g_sink = m.forward_velocity_mps() + m.yaw_rate_radps() + m.vertical_velocity_mps();
  }
  limits.max_forward_mps = 3.0;  // the planner widens v_x to its max_operator_velocity_mps
  (void)dds::validateOperatorInput(m, limits, nullptr);
}

void fuzzTrajectory(const std::uint8_t* data, std::size_t size) {
  msg::Trajectory m;
  if (!receive<msg::TrajectoryPubSubType>(data, size, &m)) return;
  Trajectory t;
  std::string why;
  if (!dds::fromMsg(m, &t, &why)) return;
  // What the follower and the planner's path display do with an accepted trajectory.
  const double t0 = t.startTime(), t1 = t.endTime();
  for (double tau : {t0, 0.5 * (t0 + t1), t1, t0 - 1.0, t1 + 1.0}) {
    if (const auto f = t.flatOutputClamped(tau)) g_sink = f->position_W.x() + f->snap_W.z();
  }
  msg::Trajectory back;
  dds::toMsg(t, m.kind(), m.sequence_number(), m.planned_from_sequence(), t0, &back);
}

void fuzzVehicleState(const std::uint8_t* data, std::size_t size) {
  msg::VehicleState m;
  if (!receive<msg::VehicleStatePubSubType>(data, size, &m)) return;
  VehicleStateSample s;
  std::string why;
  if (dds::fromMsg(m, &s, &why)) g_sink = s.position_W.norm() + s.yaw_rad;
}

void fuzzTrustState(const std::uint8_t* data, std::size_t size) {
  msg::TrustState m;
  if (!receive<msg::TrustStatePubSubType>(data, size, &m)) return;
  std::string why;
  for (std::size_t window : {std::size_t{0}, std::size_t{20}, std::size_t{64}}) {
    (void)dds::validateTrustState(m, window, &why);
  }
}

void fuzzPlannerStatus(const std::uint8_t* data, std::size_t size) {
  msg::PlannerStatus m;
  if (!receive<msg::PlannerStatusPubSubType>(data, size, &m)) return;
  std::string why;
  (void)dds::validatePlannerStatus(m, &why);
  g_sink = static_cast<double>(std::strlen(m.message().c_str()));
}

// The plain types are 2 MiB / 1.2 MiB: one of each, reused (loaned memory is never zeroed
// either, so leftovers from the previous input are realistic).
template <typename T>
T& plainSample() {
  static const std::unique_ptr<T> sample = std::make_unique<T>();
  return *sample;
}

template <typename Array>
void fillFloats(FuzzedDataProvider& in, Array* values) {
  // A prefix from the input, the rest one repeated value (finite or not) from it.
  std::size_t i = 0;
  for (; i < values->size() && in.remaining_bytes() >= sizeof(float) * 2; ++i) {
    (*values)[i] = in.ConsumeFloatingPoint<float>();
  }
  const float rest = in.ConsumeFloatingPoint<float>();
  std::fill(values->begin() + static_cast<std::ptrdiff_t>(i), values->end(), rest);
}

// Sizes near the interesting edges (2, the capacity's factors, overflow) as often as random.
std::uint32_t edgySize(FuzzedDataProvider& in) {
  static constexpr std::uint32_t kEdges[] = {0, 1, 2, 3, 16, 32, 64, 128, 129, 4096, 65536,
                                             0x80000000u, 0xffffffffu};
  return in.ConsumeBool() ? in.PickValueInArray(kEdges) : in.ConsumeIntegral<std::uint32_t>();
}

void fuzzLocalEsdf(const std::uint8_t* data, std::size_t n) {
  FuzzedDataProvider in(data, n);
  msg::LocalEsdf& m = plainSample<msg::LocalEsdf>();
  m.origin_x_m(in.ConsumeFloatingPoint<double>());
  m.origin_y_m(in.ConsumeFloatingPoint<double>());
  m.origin_z_m(in.ConsumeFloatingPoint<double>());
  m.resolution_m(in.ConsumeFloatingPoint<double>());
  m.stamp().sec(in.ConsumeIntegral<std::int32_t>());
  m.stamp().nanosec(in.ConsumeIntegral<std::uint32_t>());
  m.sequence_number(in.ConsumeIntegral<std::uint64_t>());
  m.size_x(edgySize(in));
  m.size_y(edgySize(in));
  m.size_z(edgySize(in));
  m.flags(in.ConsumeIntegral<std::uint32_t>());
  const double query[3] = {in.ConsumeFloatingPoint<double>(), in.ConsumeFloatingPoint<double>(),
                           in.ConsumeFloatingPoint<double>()};
  fillFloats(in, &m.distance_m());
  std::string why;
  if (!dds::validateLocalEsdf(m, &why)) return;
  // As planner_node.cpp / trust_node.cpp read a valid sample: an EsdfView in place.
  const EsdfView view(m.distance_m().data(),
                      Eigen::Vector3i(static_cast<int>(m.size_x()), static_cast<int>(m.size_y()),
                                      static_cast<int>(m.size_z())),
                      Eigen::Vector3d(m.origin_x_m(), m.origin_y_m(), m.origin_z_m()),
                      m.resolution_m());
  const Eigen::Vector3d origin = view.origin();
  const Eigen::Vector3d far_corner =
      origin + view.resolution() * (view.size().cast<double>() - Eigen::Vector3d::Ones());
  for (const Eigen::Vector3d& p :
       {origin, far_corner, Eigen::Vector3d(0.5 * (origin + far_corner)),
        Eigen::Vector3d(query[0], query[1], query[2])}) {
    double d = 0.0;
    Eigen::Vector3d g;
    if (view.distanceAndGradient(p, &d, &g)) g_sink = d + g.x();
    Eigen::Vector3i index;
    if (view.voxelIndex(p, &index)) {
      float v = 0.0f;
      (void)view.voxelValue(index, &v);
      g_sink = v;
    }
  }
}

void fuzzPointCloud(const std::uint8_t* data, std::size_t n) {
  FuzzedDataProvider in(data, n);
  msg::PointCloud& m = plainSample<msg::PointCloud>();
  for (double& v : m.sensor_position_m()) v = in.ConsumeFloatingPoint<double>();
  for (double& v : m.sensor_orientation_xyzw()) v = in.ConsumeFloatingPoint<double>();
  m.stamp().sec(in.ConsumeIntegral<std::int32_t>());
  m.stamp().nanosec(in.ConsumeIntegral<std::uint32_t>());
  m.sequence_number(in.ConsumeIntegral<std::uint64_t>());
  m.point_count(in.ConsumeBool() ? edgySize(in) : in.ConsumeIntegralInRange<std::uint32_t>(0, 40000));
  m.reserved(in.ConsumeIntegral<std::uint32_t>());
  fillFloats(in, &m.points_m());
  std::string why;
  if (!dds::validatePointCloud(m, &why)) return;
  // A valid cloud's points are read up to point_count (perception passes them on in place).
  double sum = 0.0;
  for (std::size_t i = 0; i < 3 * static_cast<std::size_t>(m.point_count()); ++i) {
    sum += m.points_m()[i];
  }
  g_sink = sum;
}

}  // namespace
}  // namespace trustfly

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace trustfly;
  if (size == 0) return 0;
  const std::uint8_t* body = data + 1;
  const std::size_t n = size - 1;
  switch (data[0] % kKinds) {
    case kOperatorInput: fuzzOperatorInput(body, n); break;
    case kTrajectory: fuzzTrajectory(body, n); break;
    case kVehicleState: fuzzVehicleState(body, n); break;
    case kTrustState: fuzzTrustState(body, n); break;
    case kPlannerStatus: fuzzPlannerStatus(body, n); break;
    case kLocalEsdf: fuzzLocalEsdf(body, n); break;
    default: fuzzPointCloud(body, n); break;
  }
  return 0;
}
