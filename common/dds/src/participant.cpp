#include "trustfly/dds/participant.hpp"

#include "trustfly/dds/security_check.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <set>

#ifndef TRUSTFLY_DEFAULT_QOS_PROFILES
#error "TRUSTFLY_DEFAULT_QOS_PROFILES must be defined by the build"
#endif

namespace trustfly::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v == nullptr ? std::string() : std::string(v);
}

}  // namespace

std::string identityFromParticipantName(const std::string& participant_name) {
  for (const char* prefix : {"trustfly-", "trustfly_"}) {
    const std::string p(prefix);
    if (participant_name.size() > p.size() && participant_name.compare(0, p.size(), p) == 0) {
      return participant_name.substr(p.size());
    }
  }
  return {};
}

SecurityFiles securityFiles(const std::string& security_dir, const std::string& identity,
                            const std::string& participant_name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir = fs::absolute(security_dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw DdsConfigError("DDS Security folder '" + security_dir +
                   "' does not exist (TRUSTFLY_DDS_SECURITY_DIR; make it with "
                   "orchestration/security/make_security.sh)");
  }
  SecurityFiles f;
  f.identity = !identity.empty() ? identity : env("TRUSTFLY_DDS_IDENTITY");
  if (f.identity.empty()) {
    f.identity = identityFromParticipantName(participant_name);
  }
  if (f.identity.empty()) {
    throw DdsConfigError("DDS Security is on (" + dir.string() + ") but participant '" +
                   participant_name +
                   "' has no identity: set TRUSTFLY_DDS_IDENTITY or name it trustfly-<identity>");
  }
  if (f.identity.find('/') != std::string::npos || f.identity == "." || f.identity == ".." ||
      !fs::is_directory(dir / f.identity)) {
    std::string known;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.is_directory() && fs::exists(entry.path() / "cert.pem")) {
        known += (known.empty() ? "" : ", ") + entry.path().filename().string();
      }
    }
    throw DdsConfigError("unknown DDS Security identity '" + f.identity + "': no folder " +
                   (dir / f.identity).string() + " (known: " + (known.empty() ? "none" : known) +
                   ")");
  }
  const fs::path id = dir / f.identity;
  const auto need = [&](const char* name) {
    const fs::path p = id / name;
    if (!fs::is_regular_file(p)) {
      throw DdsConfigError("DDS Security file missing: " + p.string() + " (identity '" + f.identity +
                     "')");
    }
    return p.string();
  };
  f.identity_ca = need("identity_ca.cert.pem");
  f.certificate = need("cert.pem");
  f.private_key = need("key.pem");
  f.permissions_ca = need("permissions_ca.cert.pem");
  f.governance = need("governance.p7s");
  f.permissions = need("permissions.p7s");
  return f;
}

namespace {

// The Fast DDS built-in security plugins, configured by participant properties (file: URIs).
void addSecurityProperties(fdds::DomainParticipantQos& qos, const SecurityFiles& f) {
  auto& props = qos.properties().properties();
  const auto add = [&](const std::string& name, const std::string& value) {
    props.emplace_back(name, value);
  };
  add("dds.sec.auth.plugin", "builtin.PKI-DH");
  add("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + f.identity_ca);
  add("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + f.certificate);
  add("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + f.private_key);
  add("dds.sec.access.plugin", "builtin.Access-Permissions");
  add("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + f.permissions_ca);
  add("dds.sec.access.builtin.Access-Permissions.governance", "file://" + f.governance);
  add("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + f.permissions);
  add("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace

std::string profilesFileFromEnvironment() {
  const std::string path = env("TRUSTFLY_QOS_PROFILES");
  return path.empty() ? std::string(TRUSTFLY_DEFAULT_QOS_PROFILES) : path;
}

std::string participantProfileFromEnvironment() {
  const std::string explicit_profile = env("TRUSTFLY_DDS_PARTICIPANT_PROFILE");
  if (!explicit_profile.empty()) {
    return explicit_profile;
  }
  const bool localhost_only = env("ROS_LOCALHOST_ONLY") == "1";
  const std::string network = env("TRUSTFLY_DDS_NETWORK");
  if (network == "multihost") {
    if (localhost_only) {
      std::cerr << "trustfly: ROS_LOCALHOST_ONLY=1 overrides TRUSTFLY_DDS_NETWORK=multihost\n";
      return "trustfly_localhost";
    }
    return "trustfly_multihost";
  }
  if (!network.empty() && network != "localhost") {
    throw DdsConfigError("TRUSTFLY_DDS_NETWORK='" + network + "' is not one of {localhost, multihost}");
  }
  return "trustfly_localhost";
}

void loadProfiles(const std::string& path) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(path) != 0) {
    return;
  }
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsConfigError("cannot load QoS profiles file '" + path + "' (missing or malformed XML)");
  }
  loaded.insert(path);
}

Participant::Participant(const ParticipantOptions& options) {
  profiles_file_ = options.profiles_file.empty() ? profilesFileFromEnvironment()
                                                 : options.profiles_file;
  loadProfiles(profiles_file_);
  profile_ = options.participant_profile.empty() ? participantProfileFromEnvironment()
                                                 : options.participant_profile;
  if (options.domain_id) {
    domain_id_ = *options.domain_id;
  } else if (const std::string d = env("ROS_DOMAIN_ID"); !d.empty()) {
    char* end = nullptr;
    const long v = std::strtol(d.c_str(), &end, 10);
    if (end == d.c_str() || *end != '\0' || v < 0 || v > 232) {
      throw DdsConfigError("ROS_DOMAIN_ID='" + d + "' is not an integer in [0, 232]");
    }
    domain_id_ = static_cast<int>(v);
  }

  // PLATFORM trap: never start from a copied PARTICIPANT_QOS_DEFAULT; take the named profile.
  fdds::DomainParticipantQos qos;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->get_participant_qos_from_profile(profile_, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsConfigError("unknown QoS profile '" + profile_ + "' in " + profiles_file_);
  }
  qos.name(options.name);
  const std::string security_dir =
      options.security_dir.empty() ? env("TRUSTFLY_DDS_SECURITY_DIR") : options.security_dir;
  if (!security_dir.empty()) {
    const SecurityFiles files = securityFiles(security_dir, options.security_identity, options.name);
    checkSecurityMaterial(files);  // expired, wrongly signed: DdsConfigError naming the file
    addSecurityProperties(qos, files);  // properties only: the profile's transports stay
    security_identity_ = files.identity;
    std::cerr << "trustfly: DDS Security on for '" << options.name << "': identity '"
              << files.identity << "' (" << security_dir << ")\n";
  }
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain_id_), qos);
  if (participant_ == nullptr) {
    throw DdsError("cannot create DDS participant (profile '" + profile_ + "', domain " +
                   std::to_string(domain_id_) + ")" +
                   (security_identity_.empty()
                        ? std::string()
                        : ": DDS Security identity '" + security_identity_ + "' in " +
                              security_dir + " was refused (see the Fast DDS error above)"));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    throw DdsError("cannot create DDS publisher/subscriber");
  }
}

Participant::~Participant() {
  if (participant_ != nullptr) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

fdds::Topic* Participant::topic(const std::string& dds_name, fdds::TopicDataType* type_support) {
  std::lock_guard<std::mutex> lock(mutex_);
  fdds::TypeSupport type(type_support);
  if (auto it = topics_.find(dds_name); it != topics_.end()) {
    if (it->second->get_type_name() != type.get_type_name()) {
      throw DdsError("topic '" + dds_name + "' is already bound to type " +
                     it->second->get_type_name());
    }
    return it->second;
  }
  // PLATFORM: Cyclone DDS 0.10 drops data from endpoints that announce TypeInformation.
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  if (participant_->find_type(type.get_type_name()).empty()) {
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot register DDS type " + type.get_type_name());
    }
  }
  fdds::Topic* t = participant_->create_topic(dds_name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) {
    throw DdsError("cannot create topic '" + dds_name + "'");
  }
  topics_[dds_name] = t;
  return t;
}

fdds::DataWriterQos Participant::writerQos(const std::string& profile) const {
  fdds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsConfigError("unknown QoS profile '" + profile + "' in " + profiles_file_);
  }
  return qos;
}

fdds::DataReaderQos Participant::readerQos(const std::string& profile) const {
  fdds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsConfigError("unknown QoS profile '" + profile + "' in " + profiles_file_);
  }
  return qos;
}

std::string Participant::transportSummary() const {
  const fdds::DomainParticipantQos qos = participant_->get_qos();
  std::string out = "builtin=" + std::to_string(qos.transport().use_builtin_transports ? 1 : 0) +
                    " user=[";
  bool first = true;
  for (const auto& t : qos.transport().user_transports) {
    out += first ? "" : ",";
    first = false;
    if (auto* udp = dynamic_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(t.get())) {
      out += "UDPv4(";
      for (size_t i = 0; i < udp->interfaceWhiteList.size(); ++i) {
        out += (i ? " " : "") + udp->interfaceWhiteList[i];
      }
      out += ")";
    } else if (dynamic_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(t.get())) {
      out += "SHM";
    } else {
      out += "other";
    }
  }
  // Where it listens (the configured lists; empty = the transports' defaults).
  const auto locators = [](const eprosima::fastdds::rtps::LocatorList& list) {
    std::string s;
    for (const auto& l : list) {
      s += s.empty() ? "" : ",";
      s += l.kind == LOCATOR_KIND_UDPv4
               ? "UDPv4(" + eprosima::fastrtps::rtps::IPLocator::toIPv4string(l) + ")"
               : "kind" + std::to_string(l.kind);
    }
    return s;
  };
  out += "] unicast=[" + locators(qos.wire_protocol().default_unicast_locator_list);
  out += "] meta_unicast=[" + locators(qos.wire_protocol().builtin.metatrafficUnicastLocatorList);
  return out + "]";
}

}  // namespace trustfly::dds
