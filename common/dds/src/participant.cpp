#include "trustfly/dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <cstdlib>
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
    throw DdsError("TRUSTFLY_DDS_NETWORK='" + network + "' is not one of {localhost, multihost}");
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
    throw DdsError("cannot load QoS profiles file '" + path + "' (missing or malformed XML)");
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
      throw DdsError("ROS_DOMAIN_ID='" + d + "' is not an integer in [0, 232]");
    }
    domain_id_ = static_cast<int>(v);
  }

  // PLATFORM trap: never start from a copied PARTICIPANT_QOS_DEFAULT; take the named profile.
  fdds::DomainParticipantQos qos;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->get_participant_qos_from_profile(profile_, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("unknown QoS profile '" + profile_ + "' in " + profiles_file_);
  }
  qos.name(options.name);
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain_id_), qos);
  if (participant_ == nullptr) {
    throw DdsError("cannot create DDS participant (profile '" + profile_ + "', domain " +
                   std::to_string(domain_id_) + ")");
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
    throw DdsError("unknown QoS profile '" + profile + "' in " + profiles_file_);
  }
  return qos;
}

fdds::DataReaderQos Participant::readerQos(const std::string& profile) const {
  fdds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("unknown QoS profile '" + profile + "' in " + profiles_file_);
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
  return out + "]";
}

}  // namespace trustfly::dds
