// trustfly-topics: prints the topic registry (the README's table comes from here).
#include "trustfly/dds/topics.hpp"

#include <cstdio>
#include <cstring>

int main(int argc, char** argv) {
  const bool markdown = argc > 1 && std::strcmp(argv[1], "--markdown") == 0;
  if (markdown) {
    std::printf("| ROS 2 topic | DDS topic | type | QoS profile | zero-copy | rate | publisher |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
  }
  for (const auto& t : trustfly::dds::allTopics()) {
    if (markdown) {
      std::printf("| `%s` | `%s` | `%s` | `%s` | %s | %s | %s |\n", t.ros_name.c_str(),
                  t.dds_name.c_str(), t.type_name.c_str(), t.intent.c_str(),
                  t.zero_copy ? "yes" : "no", t.rate.c_str(), t.producer.c_str());
    } else {
      std::printf("%s %s %s %s\n", t.ros_name.c_str(), t.type_name.c_str(), t.intent.c_str(),
                  t.rate.c_str());
    }
  }
  return 0;
}
