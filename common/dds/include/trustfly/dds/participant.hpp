// The one way trustfly creates a DDS participant: QoS profiles from the project's XML file
// (orchestration/qos/profiles.xml), a participant profile chosen by the network mode, and
// helpers that look writer/reader profiles up by name and fail loudly when one is unknown.
//
// Network mode (PLATFORM rule: DDS stays on loopback unless a launch file asks otherwise):
//   - default, or ROS_LOCALHOST_ONLY=1            -> profile "trustfly_localhost"
//   - TRUSTFLY_DDS_NETWORK=multihost (launch file) -> profile "trustfly_multihost"
//     (ROS_LOCALHOST_ONLY=1 wins over it, with a warning on stderr)
//   - TRUSTFLY_DDS_PARTICIPANT_PROFILE=<name>      -> that profile (benchmarks, tests, security)
// Profiles file: TRUSTFLY_QOS_PROFILES=<path>, else the repository's file compiled in.
// Domain id: the constructor argument, else ROS_DOMAIN_ID, else 0.
//
// DDS Security (docs/security.md; material made by orchestration/security/make_security.sh):
//   TRUSTFLY_DDS_SECURITY_DIR=<dir>   turns on authentication (PKI-DH), access control
//                                     (Permissions) and encryption (AES-GCM-GMAC) for every
//                                     participant of the process
//   TRUSTFLY_DDS_IDENTITY=<name>      the identity folder <dir>/<name>/ to use; without it the
//                                     identity is the participant name less its "trustfly-" or
//                                     "trustfly_" prefix ("trustfly-planner" -> planner)
// Security only adds dds.sec.* properties: the transports stay those of the chosen profile.
// An unknown identity or a missing file throws DdsError naming it.
#pragma once

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

namespace trustfly::dds {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A DdsError caused by configuration, not by the middleware at run time: an unknown QoS profile
// name (TRUSTFLY_DDS_PARTICIPANT_PROFILE, a writer/reader profile), a missing or malformed
// profiles file, a bad ROS_DOMAIN_ID / TRUSTFLY_DDS_NETWORK, a DDS Security set-up that names
// missing files. Services exit with code 2 on it (service.hpp), as on a ConfigError.
class DdsConfigError : public DdsError {
 public:
  using DdsError::DdsError;
};

struct ParticipantOptions {
  std::optional<int> domain_id;            // else ROS_DOMAIN_ID, else 0
  std::string name{"trustfly"};            // participant name shown in discovery tools
  std::string participant_profile;         // empty: chosen from the environment (see above)
  std::string profiles_file;               // empty: TRUSTFLY_QOS_PROFILES or the compiled-in file
  // DDS Security; empty: TRUSTFLY_DDS_SECURITY_DIR / TRUSTFLY_DDS_IDENTITY (see above).
  std::string security_dir;
  std::string security_identity;

  static ParticipantOptions named(std::string participant_name) {
    ParticipantOptions o;
    o.name = std::move(participant_name);
    return o;
  }
};

// Which participant profile the environment selects (exposed for tests and `trustfly status`).
std::string participantProfileFromEnvironment();
// The profiles file that will be loaded.
std::string profilesFileFromEnvironment();
// Loads a profiles file once per process (idempotent); throws DdsError naming the file.
void loadProfiles(const std::string& path);

// The DDS Security files of one identity (file paths, absolute).
struct SecurityFiles {
  std::string identity;
  std::string identity_ca, certificate, private_key;   // DDS:Auth:PKI-DH
  std::string permissions_ca, governance, permissions; // DDS:Access:Permissions
};
// Resolves the identity (explicit, else TRUSTFLY_DDS_IDENTITY, else from the participant name)
// and checks that every file exists; throws DdsError naming the identity or the missing file.
SecurityFiles securityFiles(const std::string& security_dir, const std::string& identity,
                            const std::string& participant_name);
// The identity a participant name maps to: "trustfly-planner" / "trustfly_planner" -> "planner";
// empty for other names.
std::string identityFromParticipantName(const std::string& participant_name);

class Participant {
 public:
  explicit Participant(const ParticipantOptions& options = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* raw() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  int domainId() const { return domain_id_; }
  const std::string& profile() const { return profile_; }
  // The security identity in use, or empty when DDS Security is off.
  const std::string& securityIdentity() const { return security_identity_; }

  // Registers the type (once) and creates the topic (once); the same Topic* on later calls.
  // Throws DdsError if the name is already bound to another type.
  eprosima::fastdds::dds::Topic* topic(const std::string& dds_name,
                                       eprosima::fastdds::dds::TopicDataType* type_support);

  // QoS of a named profile; throws DdsError "unknown QoS profile '<name>' in <file>".
  eprosima::fastdds::dds::DataWriterQos writerQos(const std::string& profile) const;
  eprosima::fastdds::dds::DataReaderQos readerQos(const std::string& profile) const;

  // Effective transports and listening locators, for tests and logs: e.g. "builtin=0
  // user=[SHM,UDPv4(127.0.0.1)] unicast=[UDPv4(127.0.0.1)] meta_unicast=[UDPv4(127.0.0.1)]".
  std::string transportSummary() const;

 private:
  eprosima::fastdds::dds::DomainParticipant* participant_{nullptr};
  eprosima::fastdds::dds::Publisher* publisher_{nullptr};
  eprosima::fastdds::dds::Subscriber* subscriber_{nullptr};
  int domain_id_{0};
  std::string profile_;
  std::string profiles_file_;
  std::string security_identity_;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace trustfly::dds
