// ros2msg schemas as MCAP's ros2 profile and Foxglove read them: the type's definition, then
// each dependency once after a line of 80 '=' and "MSG: pkg/Name".
#include "trustfly/bridge/ros2_schemas.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace trustfly::bridge {
namespace {

struct Section {
  std::string name, text;
};

// Splits a schema at its separator lines; the root section has an empty name.
std::vector<Section> sections(const std::string& schema) {
  const std::string sep = std::string(80, '=') + "\n";
  std::vector<Section> out{{"", ""}};
  std::istringstream lines(schema);
  std::string line;
  bool expect_header = false;
  while (std::getline(lines, line)) {
    if (line + "\n" == sep) {
      expect_header = true;
      continue;
    }
    if (expect_header) {
      EXPECT_EQ(line.rfind("MSG: ", 0), 0u) << "separator not followed by MSG: " << line;
      out.push_back({line.substr(5), ""});
      expect_header = false;
      continue;
    }
    out.back().text += line + "\n";
  }
  return out;
}

TEST(Ros2Schemas, OdometryCarriesEveryDependencyOnceDepthFirst) {
  const auto schema = ros2MsgSchema("nav_msgs/msg/Odometry");
  ASSERT_TRUE(schema);
  const std::vector<Section> s = sections(*schema);
  const std::vector<std::string> want = {"",
                                         "std_msgs/Header",
                                         "builtin_interfaces/Time",
                                         "geometry_msgs/PoseWithCovariance",
                                         "geometry_msgs/Pose",
                                         "geometry_msgs/Point",
                                         "geometry_msgs/Quaternion",
                                         "geometry_msgs/TwistWithCovariance",
                                         "geometry_msgs/Twist",
                                         "geometry_msgs/Vector3"};
  ASSERT_EQ(s.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(s[i].name, want[i]);
    EXPECT_EQ(s[i].text, *ros2MsgDefinition(i == 0 ? "nav_msgs/Odometry" : want[i])) << want[i];
  }
  EXPECT_EQ(s[0].text,
            "std_msgs/Header header\nstring child_frame_id\n"
            "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n");
  EXPECT_EQ(s[6].text, "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n");
  // the separator is exactly 80 '=' on a line of its own
  EXPECT_NE(schema->find("\n" + std::string(80, '=') + "\nMSG: std_msgs/Header\n"), std::string::npos);
  EXPECT_EQ(schema->find(std::string(81, '=')), std::string::npos);
}

TEST(Ros2Schemas, EveryTypeResolvesCompletelyAndAPrimitiveTypeIsNoDependency) {
  for (const std::string& type : ros2MsgTypes()) {
    const auto schema = ros2MsgSchema(type);
    ASSERT_TRUE(schema) << type;
    // every referenced type has exactly one section
    const std::vector<Section> s = sections(*schema);
    for (const Section& sec : s) {
      for (const std::string& dep : ros2MsgFieldTypes(sec.text)) {
        int count = 0;
        for (const Section& other : s) count += other.name == dep;
        EXPECT_EQ(count, dep == shortTypeName(type) ? 0 : 1) << type << " -> " << dep;
      }
    }
  }
  EXPECT_EQ(ros2MsgFieldTypes("float64[36] covariance\nuint8 INT8=1\n"), std::vector<std::string>{});
  EXPECT_EQ(ros2MsgFieldTypes("geometry_msgs/PoseStamped[] poses\ngeometry_msgs/PoseStamped[<=3] p\n"),
            std::vector<std::string>{"geometry_msgs/PoseStamped"});
  EXPECT_FALSE(ros2MsgSchema("trustfly_msgs/msg/TrustState"));
  EXPECT_FALSE(ros2MsgSchema("Odometry"));
}

TEST(Ros2Schemas, TypeNamesConvert) {
  EXPECT_EQ(rosTypeFromDdsName("nav_msgs::msg::dds_::Odometry_"), "nav_msgs/msg/Odometry");
  EXPECT_FALSE(rosTypeFromDdsName("nav_msgs::msg::Odometry"));
  EXPECT_FALSE(rosTypeFromDdsName("::msg::dds_::X_"));
  EXPECT_EQ(shortTypeName("nav_msgs/msg/Odometry"), "nav_msgs/Odometry");
  EXPECT_EQ(shortTypeName("nav_msgs/Odometry"), "nav_msgs/Odometry");
  EXPECT_FALSE(shortTypeName("nav_msgs/srv/Odometry"));
  EXPECT_FALSE(shortTypeName("nav_msgs/"));
  EXPECT_FALSE(shortTypeName("/Odometry"));
}

// The member name of an IDL struct member line ("  double covariance[36];  // unit"), else
// nullopt (includes, modules, constants, annotations, braces).
std::optional<std::string> idlMemberName(std::string line) {
  line = line.substr(0, line.find("//"));
  const auto first = line.find_first_not_of(" \t");
  if (first == std::string::npos) return std::nullopt;
  line = line.substr(first);
  const auto semicolon = line.find(';');
  if (semicolon == std::string::npos || line[0] == '@' || line[0] == '#' || line[0] == '}' ||
      line.rfind("const ", 0) == 0 || line.rfind("module ", 0) == 0 || line.rfind("struct ", 0) == 0) {
    return std::nullopt;
  }
  std::string decl = line.substr(0, semicolon);
  decl = decl.substr(0, decl.find('['));
  const auto space = decl.find_last_of(" \t>");
  if (space == std::string::npos) return std::nullopt;
  return decl.substr(space + 1);
}

// The same types exist as IDL under idl/ (checked against ROS 2 by tests/unit/ros2_msgs): every
// field of our .msg text must be a member of that IDL struct, with none left out.
TEST(Ros2Schemas, FieldNamesMatchTheProjectsIdl) {
  for (const std::string& type : ros2MsgTypes()) {
    const std::string pkg = type.substr(0, type.find('/'));
    const std::string name = type.substr(type.find('/') + 1);
    std::ifstream in(std::string(TRUSTFLY_IDL_ROOT) + "/" + pkg + "/msg/" + name + ".idl");
    ASSERT_TRUE(in) << type << ": no IDL file";
    std::vector<std::string> idl_fields;
    std::string line;
    while (std::getline(in, line)) {
      if (const auto member = idlMemberName(line)) idl_fields.push_back(*member);
    }
    std::vector<std::string> msg_fields;
    std::istringstream def(*ros2MsgDefinition(type));
    while (std::getline(def, line)) {
      std::istringstream words(line);
      std::string t, n;
      words >> t >> n;
      if (n.find('=') == std::string::npos) msg_fields.push_back(n);
    }
    EXPECT_EQ(msg_fields, idl_fields) << type;
  }
}

}  // namespace
}  // namespace trustfly::bridge
