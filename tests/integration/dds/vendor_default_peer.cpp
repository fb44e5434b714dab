// Test peer with Fast DDS's vendor defaults (built-in transports: UDPv4 on every interface and
// shared memory; no trustfly profile loaded), as a ROS 2 tool or any default Fast DDS program on
// the host would be. It reads /trustfly/vehicle_state and echoes every sample it receives on
// /trustfly_test/echo, until --count samples were echoed (exit 0) or --timeout-s passed (exit 3).
// It echoes only once its writer and its reader have both matched (bounded by --timeout-s; exit 4
// if they never do): the echo topic is volatile, so an echo written before this writer has matched
// trustfly's reader would never reach it. Every echo written after that is delivered (reliable,
// keep-all), so trustfly receives exactly the --count echoes this peer reports.
// Multicasts out of every interface: run it only inside a network namespace of the test's own.
//   trustfly_test_vendor_default_peer --count N [--timeout-s S] [--domain D]
#include "trustfly_msgs/msg/VehicleStatePubSubTypes.h"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace fdds = eprosima::fastdds::dds;

int main(int argc, char** argv) {
  int count = 5, domain = 0;
  double timeout_s = 30.0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--count") && i + 1 < argc) count = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--timeout-s") && i + 1 < argc) timeout_s = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--domain") && i + 1 < argc) domain = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "vendor_default_peer: unknown argument '%s'\n", argv[i]);
      return 2;
    }
  }
  // A fresh QoS object: vendor defaults, whatever profiles the factory might know.
  fdds::DomainParticipantQos participant_qos;
  participant_qos.name("vendor_default_peer");
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipant* participant = factory->create_participant(domain, participant_qos);
  if (participant == nullptr) {
    std::fprintf(stderr, "vendor_default_peer: cannot create the participant\n");
    return 2;
  }
  fdds::TypeSupport type(new trustfly_msgs::msg::VehicleStatePubSubType());
  type.register_type(participant);
  fdds::Topic* in_topic = participant->create_topic("rt/trustfly/vehicle_state",
                                                    type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::Topic* out_topic = participant->create_topic("rt/trustfly_test/echo", type.get_type_name(),
                                                     fdds::TOPIC_QOS_DEFAULT);
  fdds::Subscriber* subscriber = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::Publisher* publisher = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::DataReaderQos reader_qos = fdds::DATAREADER_QOS_DEFAULT;
  reader_qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  fdds::DataReader* reader = subscriber->create_datareader(in_topic, reader_qos);
  fdds::DataWriterQos writer_qos = fdds::DATAWRITER_QOS_DEFAULT;
  writer_qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  writer_qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;  // no echo replaced before it is acked
  fdds::DataWriter* writer = publisher->create_datawriter(out_topic, writer_qos);
  if (reader == nullptr || writer == nullptr) {
    std::fprintf(stderr, "vendor_default_peer: cannot create the reader or the writer\n");
    return 2;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  const auto matched = [&] {
    fdds::PublicationMatchedStatus pub;
    fdds::SubscriptionMatchedStatus sub;
    return writer->get_publication_matched_status(pub) == ReturnCode_t::RETCODE_OK &&
           reader->get_subscription_matched_status(sub) == ReturnCode_t::RETCODE_OK &&
           pub.current_count > 0 && sub.current_count > 0;
  };
  while (!matched() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!matched()) {
    std::fprintf(stderr, "vendor_default_peer: writer and reader not both matched within %.0f s\n",
                 timeout_s);
    participant->delete_contained_entities();
    factory->delete_participant(participant);
    return 4;
  }
  std::printf("vendor_default_peer: writer and reader matched\n");
  std::fflush(stdout);
  int echoed = 0;
  while (echoed < count && std::chrono::steady_clock::now() < deadline) {
    trustfly_msgs::msg::VehicleState sample;
    fdds::SampleInfo info;
    if (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK && info.valid_data) {
      writer->write(&sample);
      ++echoed;
      continue;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // Let the last echo be acknowledged before the participant goes.
  writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  std::printf("vendor_default_peer: echoed %d of %d\n", echoed, count);
  return echoed >= count ? 0 : 3;
}
