// Test peer for the DDS Security tests: publishes OperatorInput on rt/trustfly/operator_input
// through trustfly::dds (the real participant factory), with whatever DDS Security the
// environment asks for (TRUSTFLY_DDS_SECURITY_DIR, TRUSTFLY_DDS_IDENTITY).
//   trustfly_test_security_peer [--wait-match W] [--seconds S] [--period-ms P]
// Waits up to W seconds for a reader to match (discovery + authentication is slow on a loaded
// machine; the volatile command profile gives a late reader nothing), then publishes for S
// seconds whether or not one matched (an attacker does not wait politely).
// Exit codes: 0 published (prints "matched=<n> sent=<n>" on stderr), 2 participant refused or
// other error, 3 the writer was refused (access control).
#include "trustfly/dds/endpoint.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

int main(int argc, char** argv) {
  double seconds = 3.0, wait_match = 0.0;
  int period_ms = 20;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--wait-match") && i + 1 < argc) wait_match = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--period-ms") && i + 1 < argc) period_ms = std::atoi(argv[++i]);
  }
  std::unique_ptr<trustfly::dds::Participant> participant;
  try {
    participant = std::make_unique<trustfly::dds::Participant>(
        trustfly::dds::ParticipantOptions::named("security_peer"));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "security_peer: participant: %s\n", e.what());
    return 2;
  }
  std::unique_ptr<trustfly::dds::Writer<trustfly_msgs::msg::OperatorInputPubSubType>> writer;
  try {
    writer = std::make_unique<trustfly::dds::Writer<trustfly_msgs::msg::OperatorInputPubSubType>>(
        *participant, trustfly::dds::topics::kOperatorInput);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "security_peer: writer refused: %s\n", e.what());
    return 3;
  }
  writer->waitForMatched(1, wait_match);
  trustfly_msgs::msg::OperatorInput m;
  m.source(trustfly_msgs::msg::OperatorInput_Constants::SOURCE_KEYBOARD);
  m.forward_velocity_mps(2.0);  // full speed ahead: what an attacker would send
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  uint64_t sent = 0;
  while (std::chrono::steady_clock::now() < end) {
    m.sequence_number(sent);
    writer->write(m);
    ++sent;
    std::this_thread::sleep_for(std::chrono::milliseconds(period_ms));
  }
  std::fprintf(stderr, "security_peer: identity '%s' matched=%zu sent=%llu\n",
               participant->securityIdentity().c_str(), writer->matched(),
               static_cast<unsigned long long>(sent));
  return 0;
}
