// Two processes exchange LocalEsdf: over data sharing the reader's loaned sample lies in the
// writer's shared segment and the payload is intact; over the copy path it does not lie there
// (so the shared-segment check can fail).
#include "shm_address.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdlib>
#include <string>
#include <vector>

extern char** environ;

namespace trustfly::dds {
namespace {

uint32_t checksum(const trustfly_msgs::msg::LocalEsdf& m) {
  uint32_t sum = 0;
  for (float v : m.distance_m()) {
    sum = sum * 31u + static_cast<uint32_t>(v * 100.0f);
  }
  return sum;
}

struct Received {
  int samples = 0;
  int checksum_ok = 0;
  int in_shared_segment = 0;
  int peer_exit = -1;
};

Received receiveFromPeer(bool copy_path) {
  // The copy path of 2 MiB samples runs over the SHM copy profile of the dataplane bench, as
  // trustfly's default profile listens on UDP loopback only; the peer inherits the choice.
  if (copy_path) {
    setenv("TRUSTFLY_DDS_PARTICIPANT_PROFILE", "trustfly_bench_shm", 1);
  }
  Participant participant(trustfly::dds::ParticipantOptions::named("zero_copy_reader"));
  const TopicSpec<trustfly_msgs::msg::LocalEsdfPubSubType>& spec = topics::kLocalEsdf;
  Reader<trustfly_msgs::msg::LocalEsdfPubSubType> reader(
      participant, spec, {}, copy_path ? "bulk_copy_reader" : "bulk_zero_copy_reader");

  std::vector<std::string> args = {TRUSTFLY_ZERO_COPY_PEER, "--count", "20", "--period-ms", "20"};
  if (copy_path) args.push_back("--copy");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ), 0);

  Received r;
  uint64_t seen = 0;
  while (r.samples < 20 && reader.waitForData(seen, 10.0)) {
    seen = reader.received();
    reader.takeLoaned([&](const trustfly_msgs::msg::LocalEsdf& m) {
      ++r.samples;
      r.checksum_ok += (checksum(m) == m.flags() && m.size_x() == 128) ? 1 : 0;
      r.in_shared_segment += addressInSharedMapping(&m, "/dev/shm/fast_datasharing") ? 1 : 0;
    });
  }
  int status = 0;
  waitpid(pid, &status, 0);
  r.peer_exit = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (copy_path) {
    unsetenv("TRUSTFLY_DDS_PARTICIPANT_PROFILE");
  }
  return r;
}

TEST(ZeroCopy, TwoProcessesShareLocalEsdfInPlace) {
  const Received r = receiveFromPeer(false);
  EXPECT_EQ(r.peer_exit, 0);
  EXPECT_GE(r.samples, 15) << "reliable KEEP_LAST 2 at 50 Hz should lose almost nothing";
  EXPECT_EQ(r.checksum_ok, r.samples);
  EXPECT_EQ(r.in_shared_segment, r.samples) << "samples must be read in the writer's segment";
}

TEST(ZeroCopy, CopyPathIsDetectedAsNotShared) {
  const Received r = receiveFromPeer(true);
  EXPECT_EQ(r.peer_exit, 0);
  EXPECT_GE(r.samples, 10);
  EXPECT_EQ(r.checksum_ok, r.samples);
  EXPECT_EQ(r.in_shared_segment, 0) << "a copied sample must not pass the shared-segment check";
}

}  // namespace
}  // namespace trustfly::dds
