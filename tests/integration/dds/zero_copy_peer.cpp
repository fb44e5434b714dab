// Test peer: publishes LocalEsdf samples (zero-copy loans, or plain write() copies) with a
// deterministic payload and its checksum in `flags`, until killed or --count samples are sent.
//   trustfly_test_zero_copy_peer --count N [--copy] [--period-ms P]
#include "trustfly/dds/endpoint.hpp"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

using trustfly_msgs::msg::LocalEsdf;

// Fills the payload for sample `seq` and returns its checksum (also computed by the reader).
static uint32_t fill(LocalEsdf* m, uint64_t seq) {
  uint32_t sum = 0;
  float* d = m->distance_m().data();
  for (size_t i = 0; i < m->distance_m().size(); ++i) {
    d[i] = static_cast<float>((i * 7 + seq * 13) % 1000) * 0.01f;
    sum = sum * 31u + static_cast<uint32_t>(d[i] * 100.0f);
  }
  return sum;
}

int main(int argc, char** argv) {
  int count = 50, period_ms = 20;
  bool copy = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--count") && i + 1 < argc) count = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--period-ms") && i + 1 < argc) period_ms = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--copy")) copy = true;
  }
  try {
    trustfly::dds::Participant participant(trustfly::dds::ParticipantOptions::named("zero_copy_peer"));
    trustfly::dds::Writer<trustfly_msgs::msg::LocalEsdfPubSubType> writer(
        participant, trustfly::dds::topics::kLocalEsdf, copy ? "bulk_copy_writer" : "");
    if (!writer.waitForMatched(1, 20.0)) {
      std::fprintf(stderr, "zero_copy_peer: no reader matched\n");
      return 3;
    }
    auto scratch = copy ? std::make_unique<LocalEsdf>() : nullptr;
    for (int seq = 0; seq < count; ++seq) {
      LocalEsdf* m = copy ? scratch.get() : writer.loan();
      if (m == nullptr) {
        std::fprintf(stderr, "zero_copy_peer: loan failed\n");
        return 4;
      }
      m->size_x(128);
      m->size_y(128);
      m->size_z(32);
      m->resolution_m(0.1);
      m->sequence_number(static_cast<uint64_t>(seq));
      m->flags(fill(m, static_cast<uint64_t>(seq)));
      const bool ok = copy ? writer.write(*m) : writer.publish(m);
      if (!ok) {
        std::fprintf(stderr, "zero_copy_peer: write failed\n");
        return 5;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(period_ms));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "zero_copy_peer: %s\n", e.what());
    return 2;
  }
  return 0;
}
