#include "trustfly/bridge/ros2_schemas.hpp"

#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <sstream>

namespace trustfly::bridge {

namespace {

// pkg/Name -> .msg text (one field or constant per line, "type name[ default]" or
// "type NAME=value").
const std::map<std::string, std::string>& definitions() {
  static const std::map<std::string, std::string> table = {
      {"builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"},
      {"builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n"},
      {"rosgraph_msgs/Clock", "builtin_interfaces/Time clock\n"},
      {"std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"},
      {"std_msgs/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"},
      {"std_msgs/Float64", "float64 data\n"},
      {"geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"},
      {"geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"},
      {"geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"},
      {"geometry_msgs/Pose", "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"},
      {"geometry_msgs/PoseStamped", "std_msgs/Header header\ngeometry_msgs/Pose pose\n"},
      {"geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose pose\nfloat64[36] covariance\n"},
      {"geometry_msgs/Twist", "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n"},
      {"geometry_msgs/TwistWithCovariance",
       "geometry_msgs/Twist twist\nfloat64[36] covariance\n"},
      {"geometry_msgs/Transform",
       "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"},
      {"geometry_msgs/TransformStamped",
       "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"},
      {"nav_msgs/Odometry",
       "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
       "geometry_msgs/TwistWithCovariance twist\n"},
      {"nav_msgs/Path", "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n"},
      {"tf2_msgs/TFMessage", "geometry_msgs/TransformStamped[] transforms\n"},
      {"sensor_msgs/PointField",
       "uint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\n"
       "uint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\n"
       "string name\nuint32 offset\nuint8 datatype\nuint32 count\n"},
      {"sensor_msgs/PointCloud2",
       "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\n"
       "bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n"},
      {"sensor_msgs/CompressedImage", "std_msgs/Header header\nstring format\nuint8[] data\n"},
      {"visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"},
      {"visualization_msgs/MeshFile", "string filename\nuint8[] data\n"},
      {"visualization_msgs/Marker",
       "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n"
       "int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n"
       "int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n"
       "int32 ARROW_STRIP=12\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n"
       "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
       "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
       "builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n"
       "std_msgs/ColorRGBA[] colors\nstring texture_resource\n"
       "sensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\n"
       "string text\nstring mesh_resource\nvisualization_msgs/MeshFile mesh_file\n"
       "bool mesh_use_embedded_materials\n"},
      {"visualization_msgs/MarkerArray", "visualization_msgs/Marker[] markers\n"},
  };
  return table;
}

}  // namespace

std::optional<std::string> shortTypeName(const std::string& type) {
  const auto first = type.find('/');
  if (first == std::string::npos || first == 0) return std::nullopt;
  const auto second = type.find('/', first + 1);
  if (second == std::string::npos) {
    if (first + 1 == type.size()) return std::nullopt;
    return type;
  }
  if (type.compare(first, second - first + 1, "/msg/") != 0 || second + 1 == type.size() ||
      type.find('/', second + 1) != std::string::npos) {
    return std::nullopt;
  }
  return type.substr(0, first) + "/" + type.substr(second + 1);
}

std::optional<std::string> rosTypeFromDdsName(const std::string& dds_type) {
  const std::string mid = "::msg::dds_::";
  const auto at = dds_type.find(mid);
  if (at == std::string::npos || at == 0 || dds_type.size() < at + mid.size() + 2 ||
      dds_type.back() != '_') {
    return std::nullopt;
  }
  const std::string pkg = dds_type.substr(0, at);
  const std::string name = dds_type.substr(at + mid.size(), dds_type.size() - at - mid.size() - 1);
  if (pkg.find(':') != std::string::npos || name.find(':') != std::string::npos) return std::nullopt;
  return pkg + "/msg/" + name;
}

std::optional<std::string> ros2MsgDefinition(const std::string& type) {
  const auto name = shortTypeName(type);
  if (!name) return std::nullopt;
  const auto it = definitions().find(*name);
  if (it == definitions().end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> ros2MsgFieldTypes(const std::string& definition) {
  std::vector<std::string> out;
  std::istringstream lines(definition);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string type;
    if (!(words >> type) || type[0] == '#') continue;
    type = type.substr(0, type.find('['));  // T[N], T[], T[<=N] -> T
    if (type.find('/') == std::string::npos) continue;  // a primitive type
    if (std::find(out.begin(), out.end(), type) == out.end()) out.push_back(type);
  }
  return out;
}

std::optional<std::string> ros2MsgSchema(const std::string& type) {
  const auto root = shortTypeName(type);
  if (!root) return std::nullopt;
  const auto root_text = ros2MsgDefinition(*root);
  if (!root_text) return std::nullopt;
  std::string schema = *root_text;
  std::set<std::string> seen{*root};
  bool complete = true;
  const std::function<void(const std::string&)> append = [&](const std::string& definition) {
    for (const std::string& dep : ros2MsgFieldTypes(definition)) {
      if (!seen.insert(dep).second) continue;
      const auto text = ros2MsgDefinition(dep);
      if (!text) {
        complete = false;
        return;
      }
      schema += std::string(80, '=') + "\nMSG: " + dep + "\n" + *text;
      append(*text);
    }
  };
  append(*root_text);
  if (!complete) return std::nullopt;
  return schema;
}

std::vector<std::string> ros2MsgTypes() {
  std::vector<std::string> out;
  for (const auto& [name, text] : definitions()) out.push_back(name);
  return out;
}

}  // namespace trustfly::bridge
