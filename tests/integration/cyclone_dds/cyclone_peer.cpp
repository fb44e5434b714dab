// trustfly_cyclone_peer: a ROS 2 stand-in on Cyclone DDS (the DDS under rmw_cyclonedds_cpp),
// built from trustfly's own IDL files compiled by Cyclone's idlc. It talks to trustfly the way a
// ROS 2 node would: ROS 2 topic names (rt/...) and type names (pkg::msg::dds_::Type_), the
// rclcpp default QoS (reliable, keep last 10, volatile). No Fast DDS code in this process.
//
//   subscribes  rt/trustfly/odom (nav_msgs/Odometry), rt/clock (rosgraph_msgs/Clock),
//               rt/tf (tf2_msgs/TFMessage)
//   publishes   rt/cmd_vel (geometry_msgs/Twist): kCmd* below, at 20 Hz once matched
//
// Exit 0 once it has received --samples of each input, all plausible, and every one of its
// --commands was acknowledged; else 1 (2 for bad arguments). Prints one summary per line:
//   received odom=N clock=N tf=N sent cmd_vel=N acked=0|1
//   last_odom t x y z qx qy qz qw vx vy vz wz
//   last_tf t x y z qx qy qz qw
//   implausible <reason>       (first implausible sample, if any)
// Run it beside a mission (`trustfly_cyclone_peer --timeout 60`) or from test_cyclone_interop.
// Without CYCLONEDDS_URI it sets the loopback-only configuration (PLATFORM.md) itself.
//
// As the pilot of a live mission (`fly --pilot ros2`, tests/system/ros2_mission):
//   --forward V      send Twist{linear.x = V} (nothing else) at 20 Hz for the whole run instead
//                    of the fixed test command; --commands is then ignored
//   --planner-status also subscribe rt/trustfly/planner_status (trustfly_msgs/PlannerStatus,
//                    the planner's echo of the operator command it planned with)
//   --idle-exit S    end S seconds (wall) after /clock stopped, once it had started (the
//                    mission ended); --timeout stays the upper bound
// and the extra lines
//   first_odom t x y z
//   odom_range xmin xmax ymin ymax zmin zmax
//   clock first last
//   tf_vs_odom matched=N max_translation_m=D max_rotation=Q   (same stamps compared)
//   planner_status n=N echo=M input_count_max=K last_forward=V   (--planner-status)
// where echo counts statuses whose command_forward_velocity_mps equals V.
#include "dds/dds.h"
#include "geometry_msgs/msg/Twist.h"
#include "nav_msgs/msg/Odometry.h"
#include "rosgraph_msgs/msg/Clock.h"
#include "tf2_msgs/msg/TFMessage.h"
#include "trustfly_msgs/msg/PlannerStatus.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>

namespace {

// SIGINT / SIGTERM end the loop; the summary is still printed (a test that gives up on the peer
// still sees what it got).
volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

// The command this peer sends: exact binary fractions, so the receiver can compare with ==.
constexpr double kCmdLinearX = 0.5;
constexpr double kCmdLinearY = -0.25;
constexpr double kCmdLinearZ = 0.125;
constexpr double kCmdAngularZ = 0.375;
constexpr double kCmdPeriodS = 0.05;  // 20 Hz, like teleop_twist_keyboard's repeat rate

// PLATFORM.md: Cyclone on loopback only, unicast discovery to 127.0.0.1 (interoperates with
// trustfly's trustfly_localhost Fast DDS profile).
constexpr const char* kLoopbackUri =
    "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface "
    "address=\"127.0.0.1\"/></Interfaces><AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/>"
    "</Peers></Discovery></Domain></CycloneDDS>";

// idlc names the type after the IDL module path ("nav_msgs::msg::Odometry"); ROS 2's DDS mapping
// (and fastddsgen -typeros2) names it "nav_msgs::msg::dds_::Odometry_". Types only match across
// vendors by name, so the peer registers a copy of the descriptor under the ROS 2 name.
dds_topic_descriptor_t ros2Descriptor(const dds_topic_descriptor_t& d, const char* ros2_name) {
  return dds_topic_descriptor_t{d.m_size,           d.m_align,      d.m_flagset,
                                d.m_nkeys,          ros2_name,      d.m_keys,
                                d.m_nops,           d.m_ops,        d.m_meta,
                                d.type_information, d.type_mapping, d.restrict_data_representation};
}

const dds_topic_descriptor_t kOdomDesc =
    ros2Descriptor(nav_msgs_msg_Odometry_desc, "nav_msgs::msg::dds_::Odometry_");
const dds_topic_descriptor_t kClockDesc =
    ros2Descriptor(rosgraph_msgs_msg_Clock_desc, "rosgraph_msgs::msg::dds_::Clock_");
const dds_topic_descriptor_t kTfDesc =
    ros2Descriptor(tf2_msgs_msg_TFMessage_desc, "tf2_msgs::msg::dds_::TFMessage_");
const dds_topic_descriptor_t kTwistDesc =
    ros2Descriptor(geometry_msgs_msg_Twist_desc, "geometry_msgs::msg::dds_::Twist_");
const dds_topic_descriptor_t kPlannerStatusDesc = ros2Descriptor(
    trustfly_msgs_msg_PlannerStatus_desc, "trustfly_msgs::msg::dds_::PlannerStatus_");

struct Options {
  double timeout_s{10.0};
  int samples{20};
  int commands{20};
  int domain{-1};  // -1: ROS_DOMAIN_ID, else 0
  bool pilot{false};  // --forward given: live-mission pilot
  double forward_mps{0.0};
  bool planner_status{false};
  double idle_exit_s{0.0};  // 0: off
};

bool parseArgs(int argc, char** argv, Options* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--planner-status") {
      o->planner_status = true;
      continue;
    }
    if (i + 1 >= argc) {
      return false;
    }
    const char* v = argv[++i];
    if (a == "--timeout") {
      o->timeout_s = std::atof(v);
    } else if (a == "--samples") {
      o->samples = std::atoi(v);
    } else if (a == "--commands") {
      o->commands = std::atoi(v);
    } else if (a == "--domain") {
      o->domain = std::atoi(v);
    } else if (a == "--forward") {
      o->pilot = true;
      o->forward_mps = std::atof(v);
    } else if (a == "--idle-exit") {
      o->idle_exit_s = std::atof(v);
    } else {
      return false;
    }
  }
  return o->timeout_s > 0.0 && o->samples >= 0 && o->commands >= 0 &&
         std::isfinite(o->forward_mps) && o->idle_exit_s >= 0.0;
}

double timeS(const builtin_interfaces_msg_Time& t) { return t.sec + 1e-9 * t.nanosec; }

bool finite3(double a, double b, double c) {
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
}

bool unitQuaternion(const geometry_msgs_msg_Quaternion& q) {
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return std::isfinite(n) && std::fabs(n - 1.0) < 1e-6;
}

bool validStamp(const builtin_interfaces_msg_Time& t) {
  return t.sec >= 0 && t.nanosec < 1000000000u;
}

bool same(const char* s, const char* want) { return s != nullptr && std::strcmp(s, want) == 0; }

// Plausible: frames map -> base_link, finite values, a unit quaternion, inside a generous box
// around the 70 m x 20 m forest, at a quadrotor's speeds.
const char* checkOdom(const nav_msgs_msg_Odometry& m) {
  const auto& p = m.pose.pose.position;
  const auto& v = m.twist.twist.linear;
  const auto& w = m.twist.twist.angular;
  if (!same(m.header.frame_id, "map") || !same(m.child_frame_id, "base_link")) {
    return "odom frames are not map -> base_link";
  }
  if (!validStamp(m.header.stamp)) {
    return "odom stamp invalid";
  }
  if (!finite3(p.x, p.y, p.z) || !finite3(v.x, v.y, v.z) || !finite3(w.x, w.y, w.z)) {
    return "odom has non-finite values";
  }
  if (!unitQuaternion(m.pose.pose.orientation)) {
    return "odom orientation is not a unit quaternion";
  }
  if (std::fabs(p.x) > 1000.0 || std::fabs(p.y) > 1000.0 || std::fabs(p.z) > 100.0) {
    return "odom position outside any plausible world";
  }
  if (std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z) > 50.0) {
    return "odom speed above 50 m/s";
  }
  for (double c : m.pose.covariance) {
    if (!std::isfinite(c)) {
      return "odom pose covariance non-finite";
    }
  }
  return nullptr;
}

const char* checkTf(const tf2_msgs_msg_TFMessage& m,
                    const geometry_msgs_msg_TransformStamped** base) {
  if (m.transforms._length == 0) {
    return "tf message without transforms";
  }
  for (uint32_t i = 0; i < m.transforms._length; ++i) {
    const auto& t = m.transforms._buffer[i];
    const auto& x = t.transform.translation;
    if (!validStamp(t.header.stamp) || !finite3(x.x, x.y, x.z) ||
        !unitQuaternion(t.transform.rotation)) {
      return "tf transform invalid (stamp, translation or rotation)";
    }
    if (same(t.header.frame_id, "map") && same(t.child_frame_id, "base_link")) {
      *base = &t;
    }
  }
  return nullptr;
}

// Position and orientation of base_link in map at one stamp (odom or tf).
using Pose7 = std::array<double, 7>;  // x y z qx qy qz qw
constexpr std::size_t kMaxPoses = 20000;  // 200 s at 100 Hz

void remember(std::map<long long, Pose7>* poses, long long stamp_ns, const Pose7& pose) {
  (*poses)[stamp_ns] = pose;
  if (poses->size() > kMaxPoses) {
    poses->erase(poses->begin());
  }
}

long long stampNs(const builtin_interfaces_msg_Time& t) {
  return static_cast<long long>(t.sec) * 1000000000LL + t.nanosec;
}

struct State {
  int odom{0}, clock{0}, tf{0};
  double last_clock_s{-1.0};
  double first_clock_s{-1.0};
  std::string first_odom;
  double range[6] = {INFINITY, -INFINITY, INFINITY, -INFINITY, INFINITY, -INFINITY};
  std::map<long long, Pose7> odom_poses, tf_poses;
  int statuses{0}, echoes{0};
  unsigned input_count_max{0};
  double last_status_forward{NAN};
  std::string implausible;
  std::string last_odom, last_tf;
  void flag(const char* why) {
    if (why != nullptr && implausible.empty()) {
      implausible = why;
    }
  }
};

// Takes everything available from one reader (loaned samples), handing each valid one to fn.
template <typename T, typename F>
void drain(dds_entity_t reader, F&& fn) {
  constexpr size_t kBatch = 16;
  void* samples[kBatch] = {nullptr};
  dds_sample_info_t infos[kBatch];
  for (;;) {
    const dds_return_t n = dds_take(reader, samples, infos, kBatch, kBatch);
    if (n <= 0) {
      return;
    }
    for (dds_return_t i = 0; i < n; ++i) {
      if (infos[i].valid_data) {
        fn(*static_cast<const T*>(samples[i]));
      }
    }
    dds_return_loan(reader, samples, n);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!parseArgs(argc, argv, &opt)) {
    std::fprintf(stderr,
                 "usage: %s [--timeout S] [--samples N] [--commands N] [--domain D]\n"
                 "          [--forward V] [--planner-status] [--idle-exit S]\n",
                 argv[0]);
    return 2;
  }
  if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    setenv("CYCLONEDDS_URI", kLoopbackUri, 1);  // before any DDS call: read at domain creation
  }
  int domain = opt.domain;
  if (domain < 0) {
    const char* env = std::getenv("ROS_DOMAIN_ID");
    domain = env != nullptr ? std::atoi(env) : 0;
  }

  const dds_entity_t participant =
      dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  if (participant < 0) {
    std::fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(-participant));
    return 1;
  }
  // rclcpp's default QoS: reliable, keep last 10, volatile.
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 10);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);

  const dds_entity_t odom_topic =
      dds_create_topic(participant, &kOdomDesc, "rt/trustfly/odom", nullptr, nullptr);
  const dds_entity_t clock_topic =
      dds_create_topic(participant, &kClockDesc, "rt/clock", nullptr, nullptr);
  const dds_entity_t tf_topic = dds_create_topic(participant, &kTfDesc, "rt/tf", nullptr, nullptr);
  const dds_entity_t cmd_topic =
      dds_create_topic(participant, &kTwistDesc, "rt/cmd_vel", nullptr, nullptr);
  const dds_entity_t odom_reader = dds_create_reader(participant, odom_topic, qos, nullptr);
  const dds_entity_t clock_reader = dds_create_reader(participant, clock_topic, qos, nullptr);
  const dds_entity_t tf_reader = dds_create_reader(participant, tf_topic, qos, nullptr);
  const dds_entity_t cmd_writer = dds_create_writer(participant, cmd_topic, qos, nullptr);
  // PlannerStatus: the planner's "status" intent is reliable, keep last 16, volatile; a reliable
  // keep-last reader of any depth matches it.
  dds_entity_t status_topic = 0, status_reader = 0;
  if (opt.planner_status) {
    status_topic = dds_create_topic(participant, &kPlannerStatusDesc, "rt/trustfly/planner_status",
                                    nullptr, nullptr);
    status_reader = status_topic < 0 ? status_topic
                                     : dds_create_reader(participant, status_topic, qos, nullptr);
  }
  dds_delete_qos(qos);
  for (dds_entity_t e : {odom_topic, clock_topic, tf_topic, cmd_topic, odom_reader, clock_reader,
                         tf_reader, cmd_writer, status_topic, status_reader}) {
    if (e < 0) {
      std::fprintf(stderr, "cannot create a DDS entity: %s\n", dds_strretcode(-e));
      dds_delete(participant);
      return 1;
    }
  }

  State s;
  int sent = 0;
  const dds_time_t start = dds_time();
  const dds_time_t deadline = start + static_cast<dds_time_t>(opt.timeout_s * 1e9);
  dds_time_t next_cmd = start;
  dds_time_t last_clock_wall = 0;
  char line[512];
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  while (dds_time() < deadline && g_stop == 0) {
    drain<nav_msgs_msg_Odometry>(odom_reader, [&](const nav_msgs_msg_Odometry& m) {
      ++s.odom;
      s.flag(checkOdom(m));
      const auto& p = m.pose.pose.position;
      const auto& q = m.pose.pose.orientation;
      const auto& v = m.twist.twist.linear;
      std::snprintf(line, sizeof line,
                    "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g "
                    "%.17g %.17g %.17g",
                    timeS(m.header.stamp), p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z,
                    m.twist.twist.angular.z);
      s.last_odom = line;
      if (s.first_odom.empty()) {
        std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g", timeS(m.header.stamp), p.x,
                      p.y, p.z);
        s.first_odom = line;
      }
      const double xyz[3] = {p.x, p.y, p.z};
      for (int k = 0; k < 3; ++k) {
        s.range[2 * k] = std::min(s.range[2 * k], xyz[k]);
        s.range[2 * k + 1] = std::max(s.range[2 * k + 1], xyz[k]);
      }
      remember(&s.odom_poses, stampNs(m.header.stamp), {p.x, p.y, p.z, q.x, q.y, q.z, q.w});
    });
    drain<rosgraph_msgs_msg_Clock>(clock_reader, [&](const rosgraph_msgs_msg_Clock& m) {
      ++s.clock;
      if (!validStamp(m.clock)) {
        s.flag("clock stamp invalid");
      } else if (timeS(m.clock) < s.last_clock_s) {
        s.flag("clock went backwards");
      }
      if (s.first_clock_s < 0.0) {
        s.first_clock_s = timeS(m.clock);
      }
      s.last_clock_s = timeS(m.clock);
      last_clock_wall = dds_time();
    });
    drain<tf2_msgs_msg_TFMessage>(tf_reader, [&](const tf2_msgs_msg_TFMessage& m) {
      const geometry_msgs_msg_TransformStamped* base = nullptr;
      s.flag(checkTf(m, &base));
      if (base == nullptr) {
        return;  // other transforms are fine, but only map -> base_link counts
      }
      ++s.tf;
      const auto& x = base->transform.translation;
      const auto& q = base->transform.rotation;
      std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g",
                    timeS(base->header.stamp), x.x, x.y, x.z, q.x, q.y, q.z, q.w);
      s.last_tf = line;
      remember(&s.tf_poses, stampNs(base->header.stamp), {x.x, x.y, x.z, q.x, q.y, q.z, q.w});
    });
    if (opt.planner_status) {
      drain<trustfly_msgs_msg_PlannerStatus>(
          status_reader, [&](const trustfly_msgs_msg_PlannerStatus& m) {
            ++s.statuses;
            s.last_status_forward = m.command_forward_velocity_mps;
            s.input_count_max = std::max<unsigned>(s.input_count_max, m.input_count);
            if (opt.pilot && m.command_forward_velocity_mps == opt.forward_mps) {
              ++s.echoes;
            }
          });
    }

    dds_publication_matched_status_t matched{};
    dds_get_publication_matched_status(cmd_writer, &matched);
    const dds_time_t now = dds_time();
    if (matched.current_count > 0 && (opt.pilot || sent < opt.commands) && now >= next_cmd) {
      geometry_msgs_msg_Twist cmd{};
      if (opt.pilot) {
        cmd.linear.x = opt.forward_mps;  // forward only: no yaw, no climb
      } else {
        cmd.linear.x = kCmdLinearX;
        cmd.linear.y = kCmdLinearY;
        cmd.linear.z = kCmdLinearZ;
        cmd.angular.z = kCmdAngularZ;
      }
      if (dds_write(cmd_writer, &cmd) == DDS_RETCODE_OK) {
        ++sent;
      }
      next_cmd = now + static_cast<dds_time_t>(kCmdPeriodS * 1e9);
    }
    if (opt.pilot) {
      // A pilot flies until the mission ends (its clock stops) or the timeout.
      if (opt.idle_exit_s > 0.0 && last_clock_wall != 0 &&
          now - last_clock_wall > static_cast<dds_time_t>(opt.idle_exit_s * 1e9)) {
        break;
      }
    } else if (s.odom >= opt.samples && s.clock >= opt.samples && s.tf >= opt.samples &&
               sent >= opt.commands) {
      break;
    }
    dds_sleepfor(DDS_MSECS(2));
  }
  // Reliable delivery of the last commands before the writer disappears.
  const bool acked = dds_wait_for_acks(cmd_writer, DDS_SECS(2)) == DDS_RETCODE_OK;

  std::printf("received odom=%d clock=%d tf=%d sent cmd_vel=%d acked=%d\n", s.odom, s.clock, s.tf,
              sent, acked ? 1 : 0);
  if (!s.last_odom.empty()) {
    std::printf("last_odom %s\n", s.last_odom.c_str());
  }
  if (!s.last_tf.empty()) {
    std::printf("last_tf %s\n", s.last_tf.c_str());
  }
  if (!s.first_odom.empty()) {
    std::printf("first_odom %s\n", s.first_odom.c_str());
    std::printf("odom_range %.6f %.6f %.6f %.6f %.6f %.6f\n", s.range[0], s.range[1], s.range[2],
                s.range[3], s.range[4], s.range[5]);
  }
  if (s.clock > 0) {
    std::printf("clock %.9f %.9f\n", s.first_clock_s, s.last_clock_s);
  }
  // tf and odom of the same state tick must agree (both are the simulator's state).
  int tf_matched = 0;
  double max_translation_m = 0.0, max_rotation = 0.0;
  for (const auto& [stamp, tf] : s.tf_poses) {
    const auto it = s.odom_poses.find(stamp);
    if (it == s.odom_poses.end()) {
      continue;
    }
    ++tf_matched;
    const Pose7& o = it->second;
    const double dx = tf[0] - o[0], dy = tf[1] - o[1], dz = tf[2] - o[2];
    max_translation_m = std::max(max_translation_m, std::sqrt(dx * dx + dy * dy + dz * dz));
    // 1 - |<q_tf, q_odom>|: 0 for the same rotation (q and -q alike).
    const double dot = tf[3] * o[3] + tf[4] * o[4] + tf[5] * o[5] + tf[6] * o[6];
    max_rotation = std::max(max_rotation, 1.0 - std::fabs(dot));
  }
  std::printf("tf_vs_odom matched=%d max_translation_m=%.3g max_rotation=%.3g\n", tf_matched,
              max_translation_m, max_rotation);
  if (opt.planner_status) {
    std::printf("planner_status n=%d echo=%d input_count_max=%u last_forward=%.17g\n", s.statuses,
                s.echoes, s.input_count_max, s.last_status_forward);
  }
  if (!s.implausible.empty()) {
    std::printf("implausible %s\n", s.implausible.c_str());
  }
  std::fflush(stdout);
  dds_delete(participant);
  const bool ok = s.odom >= opt.samples && s.clock >= opt.samples && s.tf >= opt.samples &&
                  (opt.pilot || sent >= opt.commands) && acked && s.implausible.empty() &&
                  (!opt.pilot || !opt.planner_status || s.echoes > 0);
  return ok ? 0 : 1;
}
