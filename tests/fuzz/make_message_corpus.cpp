// Writes the seed corpus of fuzz_messages (tests/fuzz/corpus/messages): one valid serialised
// sample of every ordinary type, and a few broken ones, each prefixed with its selector byte
// (fuzz_messages.cpp). The plain types (LocalEsdf, PointCloud) get short byte strings: their
// fields come from FuzzedDataProvider, which libFuzzer steers without help.
//   fuzz_make_message_corpus DIR
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace trustfly {
namespace {

namespace msg = trustfly_msgs::msg;

std::string g_dir;
int g_written = 0;

void write(const std::string& name, std::uint8_t selector, const std::vector<std::uint8_t>& body) {
  std::ofstream out(g_dir + "/" + name, std::ios::binary);
  out.put(static_cast<char>(selector));
  out.write(reinterpret_cast<const char*>(body.data()), static_cast<std::streamsize>(body.size()));
  ++g_written;
}

template <typename PubSubT>
std::vector<std::uint8_t> serialise(const typename PubSubT::type& m) {
  PubSubT type;
  auto* sample = const_cast<typename PubSubT::type*>(&m);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(sample)());
  if (!type.serialize(sample, &payload)) {
    std::fprintf(stderr, "cannot serialise\n");
    std::exit(1);
  }
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

Trajectory sampleTrajectory(int pieces) {
  std::vector<PolynomialPiece> p(static_cast<std::size_t>(pieces));
  for (int i = 0; i < pieces; ++i) {
    p[static_cast<std::size_t>(i)].duration_s = 0.25;
    p[static_cast<std::size_t>(i)].coeffs_W(0, 0) = 1.5 + 0.5 * i;
    p[static_cast<std::size_t>(i)].coeffs_W(0, 1) = 2.0;
    p[static_cast<std::size_t>(i)].coeffs_W(2, 0) = 1.0;
  }
  return Trajectory(3.0, std::move(p));
}

}  // namespace
}  // namespace trustfly

int main(int argc, char** argv) {
  using namespace trustfly;
  namespace dds = trustfly::dds;
  namespace msg = trustfly_msgs::msg;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  g_dir = argv[1];

  msg::OperatorInput input;
  input.stamp(dds::timeToMsg(1.25));
  input.sequence_number(25);
  input.forward_velocity_mps(1.5);
  input.yaw_rate_radps(-0.25);
  input.input_count(3);
  write("operator_input_valid", 0, serialise<msg::OperatorInputPubSubType>(input));
  input.forward_velocity_mps(NAN);
  write("operator_input_nan", 0, serialise<msg::OperatorInputPubSubType>(input));

  msg::Trajectory traj;
  dds::toMsg(sampleTrajectory(4), msg::Trajectory_Constants::KIND_OPTIMISED, 7, 35, 3.0, &traj);
  write("trajectory_valid", 1, serialise<msg::TrajectoryPubSubType>(traj));
  traj.durations_s()[2] = -0.25;
  write("trajectory_negative_duration", 1, serialise<msg::TrajectoryPubSubType>(traj));
  std::vector<std::uint8_t> bad_encapsulation = serialise<msg::TrajectoryPubSubType>(traj);
  bad_encapsulation[1] = 0x04;  // not a CDR kind
  write("trajectory_bad_encapsulation", 1, bad_encapsulation);

  VehicleStateSample state;
  state.time_s = 2.5;
  state.sequence = 250;
  state.position_W = {3.0, 0.5, 1.0};
  state.velocity_W = {1.5, 0.0, 0.0};
  msg::VehicleState vs;
  dds::toMsg(state, &vs);
  write("vehicle_state_valid", 2, serialise<msg::VehicleStatePubSubType>(vs));
  std::vector<std::uint8_t> truncated = serialise<msg::VehicleStatePubSubType>(vs);
  truncated.resize(truncated.size() / 2);
  write("vehicle_state_truncated", 2, truncated);

  msg::TrustState trust;
  trust.stamp(dds::timeToMsg(2.5));
  trust.sequence_number(250);
  trust.trust(0.8);
  trust.safety(0.9);
  trust.visibility(0.7);
  for (int i = 0; i < 5; ++i) {
    trust.safety_since_update().push_back(0.9);
    trust.visibility_since_update().push_back(0.7);
  }
  write("trust_state_valid", 3, serialise<msg::TrustStatePubSubType>(trust));
  trust.visibility_since_update().pop_back();
  write("trust_state_uneven", 3, serialise<msg::TrustStatePubSubType>(trust));

  msg::PlannerStatus status;
  status.stamp(dds::timeToMsg(2.5));
  status.planned_from_sequence(250);
  status.message("optimised");
  status.total_ms(3.5);
  status.trust_used(0.8);
  status.safety_distance_m(0.5);
  status.trust_spread(NAN);  // not computed: valid
  status.selected(true);
  status.optimizer_samples(32);
  status.obstacle_active_samples(4);
  write("planner_status_valid", 4, serialise<msg::PlannerStatusPubSubType>(status));
  status.trust_spread(INFINITY);
  write("planner_status_infinite_spread", 4, serialise<msg::PlannerStatusPubSubType>(status));
  status.trust_spread(0.1);
  status.result(42);
  write("planner_status_unknown_result", 4, serialise<msg::PlannerStatusPubSubType>(status));

  std::vector<std::uint8_t> header(160);
  for (std::size_t i = 0; i < header.size(); ++i) header[i] = static_cast<std::uint8_t>(i * 37);
  write("local_esdf_bytes", 5, header);
  write("point_cloud_bytes", 6, header);
  std::printf("%d seeds written to %s\n", g_written, g_dir.c_str());
  return 0;
}
