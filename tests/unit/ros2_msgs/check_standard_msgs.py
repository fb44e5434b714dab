#!/usr/bin/python3
"""Field-by-field check: every standard ROS 2 message written as IDL under idl/ must match its
public ROS 2 definition (Humble and Jazzy agree on all of these): member names, types, order,
array bounds, constants and default values. The reference table below is written from the .msg
files of the ROS 2 repositories (cited per package); what we compare it with is what ROS 2's own
IDL parser (rosidl_parser, Debian's python3-rosidl) makes of our idl/ files. A negative control
mutates a copy of one IDL file and requires the comparison to fail, proving it can.

    check_standard_msgs.py IDL_ROOT
"""
import pathlib
import shutil
import sys
import tempfile

try:
    from rosidl_parser.definition import (Array, BasicType, BoundedSequence, BoundedString,
                                          BoundedWString, IdlLocator, Message, NamespacedType,
                                          UnboundedSequence, UnboundedString, UnboundedWString)
    from rosidl_parser.parser import parse_idl_file
except ImportError as e:  # pragma: no cover
    print(f"rosidl_parser not importable ({e}); run with Debian's /usr/bin/python3 and install "
          "python3-rosidl", file=sys.stderr)
    sys.exit(2)

# Reference definitions in .msg notation: "pkg/Type" for nested messages (ROS 2's package-
# relative names such as `UVCoordinate` written out in full), `T[N]` fixed arrays, `T[]`
# unbounded sequences, `T[<=N]` bounded ones. Each entry: fields [(type, name[, default])],
# constants [(type, name, value)].
REFERENCE = {
    # ros2/rcl_interfaces builtin_interfaces/msg/Time.msg, Duration.msg
    "builtin_interfaces/Time": {
        "fields": [("int32", "sec"), ("uint32", "nanosec")]},
    "builtin_interfaces/Duration": {
        "fields": [("int32", "sec"), ("uint32", "nanosec")]},
    # ros2/rcl_interfaces rosgraph_msgs/msg/Clock.msg
    "rosgraph_msgs/Clock": {
        "fields": [("builtin_interfaces/Time", "clock")]},
    # ros2/common_interfaces std_msgs/msg/Header.msg, ColorRGBA.msg, Float64.msg
    "std_msgs/Header": {
        "fields": [("builtin_interfaces/Time", "stamp"), ("string", "frame_id")]},
    "std_msgs/ColorRGBA": {
        "fields": [("float32", "r"), ("float32", "g"), ("float32", "b"), ("float32", "a")]},
    "std_msgs/Float64": {
        "fields": [("float64", "data")]},
    # ros2/common_interfaces geometry_msgs/msg/*.msg
    "geometry_msgs/Point": {
        "fields": [("float64", "x"), ("float64", "y"), ("float64", "z")]},
    "geometry_msgs/Vector3": {
        "fields": [("float64", "x"), ("float64", "y"), ("float64", "z")]},
    "geometry_msgs/Quaternion": {  # "float64 x 0 ... float64 w 1": defaults to the identity
        "fields": [("float64", "x", 0.0), ("float64", "y", 0.0), ("float64", "z", 0.0),
                   ("float64", "w", 1.0)]},
    "geometry_msgs/Pose": {
        "fields": [("geometry_msgs/Point", "position"),
                   ("geometry_msgs/Quaternion", "orientation")]},
    "geometry_msgs/PoseStamped": {
        "fields": [("std_msgs/Header", "header"), ("geometry_msgs/Pose", "pose")]},
    "geometry_msgs/PoseWithCovariance": {
        "fields": [("geometry_msgs/Pose", "pose"), ("float64[36]", "covariance")]},
    "geometry_msgs/Twist": {
        "fields": [("geometry_msgs/Vector3", "linear"), ("geometry_msgs/Vector3", "angular")]},
    "geometry_msgs/TwistWithCovariance": {
        "fields": [("geometry_msgs/Twist", "twist"), ("float64[36]", "covariance")]},
    "geometry_msgs/Transform": {
        "fields": [("geometry_msgs/Vector3", "translation"),
                   ("geometry_msgs/Quaternion", "rotation")]},
    "geometry_msgs/TransformStamped": {
        "fields": [("std_msgs/Header", "header"), ("string", "child_frame_id"),
                   ("geometry_msgs/Transform", "transform")]},
    # ros2/common_interfaces nav_msgs/msg/Odometry.msg, Path.msg
    "nav_msgs/Odometry": {
        "fields": [("std_msgs/Header", "header"), ("string", "child_frame_id"),
                   ("geometry_msgs/PoseWithCovariance", "pose"),
                   ("geometry_msgs/TwistWithCovariance", "twist")]},
    "nav_msgs/Path": {
        "fields": [("std_msgs/Header", "header"), ("geometry_msgs/PoseStamped[]", "poses")]},
    # ros2/common_interfaces sensor_msgs/msg/PointField.msg, PointCloud2.msg, CompressedImage.msg
    "sensor_msgs/PointField": {
        "fields": [("string", "name"), ("uint32", "offset"), ("uint8", "datatype"),
                   ("uint32", "count")],
        "constants": [("uint8", "INT8", 1), ("uint8", "UINT8", 2), ("uint8", "INT16", 3),
                      ("uint8", "UINT16", 4), ("uint8", "INT32", 5), ("uint8", "UINT32", 6),
                      ("uint8", "FLOAT32", 7), ("uint8", "FLOAT64", 8)]},
    "sensor_msgs/PointCloud2": {
        "fields": [("std_msgs/Header", "header"), ("uint32", "height"), ("uint32", "width"),
                   ("sensor_msgs/PointField[]", "fields"), ("bool", "is_bigendian"),
                   ("uint32", "point_step"), ("uint32", "row_step"), ("uint8[]", "data"),
                   ("bool", "is_dense")]},
    "sensor_msgs/CompressedImage": {
        "fields": [("std_msgs/Header", "header"), ("string", "format"), ("uint8[]", "data")]},
    # ros2/common_interfaces visualization_msgs/msg/Marker.msg, MarkerArray.msg,
    # UVCoordinate.msg, MeshFile.msg (Humble and later: texture and mesh_file fields)
    "visualization_msgs/UVCoordinate": {
        "fields": [("float32", "u"), ("float32", "v")]},
    "visualization_msgs/MeshFile": {
        "fields": [("string", "filename"), ("uint8[]", "data")]},
    "visualization_msgs/Marker": {
        "fields": [("std_msgs/Header", "header"), ("string", "ns"), ("int32", "id"),
                   ("int32", "type"), ("int32", "action"), ("geometry_msgs/Pose", "pose"),
                   ("geometry_msgs/Vector3", "scale"), ("std_msgs/ColorRGBA", "color"),
                   ("builtin_interfaces/Duration", "lifetime"), ("bool", "frame_locked"),
                   ("geometry_msgs/Point[]", "points"), ("std_msgs/ColorRGBA[]", "colors"),
                   ("string", "texture_resource"), ("sensor_msgs/CompressedImage", "texture"),
                   ("visualization_msgs/UVCoordinate[]", "uv_coordinates"), ("string", "text"),
                   ("string", "mesh_resource"), ("visualization_msgs/MeshFile", "mesh_file"),
                   ("bool", "mesh_use_embedded_materials")],
        "constants": [("int32", "ARROW", 0), ("int32", "CUBE", 1), ("int32", "SPHERE", 2),
                      ("int32", "CYLINDER", 3), ("int32", "LINE_STRIP", 4),
                      ("int32", "LINE_LIST", 5), ("int32", "CUBE_LIST", 6),
                      ("int32", "SPHERE_LIST", 7), ("int32", "POINTS", 8),
                      ("int32", "TEXT_VIEW_FACING", 9), ("int32", "MESH_RESOURCE", 10),
                      ("int32", "TRIANGLE_LIST", 11), ("int32", "ARROW_STRIP", 12),
                      ("int32", "ADD", 0), ("int32", "MODIFY", 0), ("int32", "DELETE", 2),
                      ("int32", "DELETEALL", 3)]},
    "visualization_msgs/MarkerArray": {
        "fields": [("visualization_msgs/Marker[]", "markers")]},
    # ros2/geometry2 tf2_msgs/msg/TFMessage.msg
    "tf2_msgs/TFMessage": {
        "fields": [("geometry_msgs/TransformStamped[]", "transforms")]},
}

# rosidl_parser's IDL basic type names -> .msg names.
_BASIC = {"double": "float64", "float": "float32", "boolean": "bool", "octet": "byte",
          "long double": "long double"}


def msg_type(t):
    """An IDL member type as rosidl_parser sees it, in .msg notation."""
    if isinstance(t, Array):
        return f"{msg_type(t.value_type)}[{t.size}]"
    if isinstance(t, BoundedSequence):
        return f"{msg_type(t.value_type)}[<={t.maximum_size}]"
    if isinstance(t, UnboundedSequence):
        return f"{msg_type(t.value_type)}[]"
    if isinstance(t, BoundedString):
        return f"string<={t.maximum_size}"
    if isinstance(t, UnboundedString):
        return "string"
    if isinstance(t, BoundedWString):
        return f"wstring<={t.maximum_size}"
    if isinstance(t, UnboundedWString):
        return "wstring"
    if isinstance(t, NamespacedType):
        ns = [n for n in t.namespaces if n != "msg"]
        return "/".join(ns + [t.name])
    if isinstance(t, BasicType):
        return _BASIC.get(t.typename, t.typename)
    return f"<unknown {type(t).__name__}>"


def parsed(root, name):
    """(fields, constants) of pkg/Type parsed from ROOT/pkg/msg/Type.idl."""
    pkg, typ = name.split("/")
    rel = pathlib.Path(pkg) / "msg" / f"{typ}.idl"
    content = parse_idl_file(IdlLocator(pathlib.Path(root), rel)).content
    messages = content.get_elements_of_type(Message)
    if len(messages) != 1:
        raise ValueError(f"{rel}: expected one message, found {len(messages)}")
    msg = messages[0]
    fields = []
    for m in msg.structure.members:
        default = m.get_annotation_value("default")["value"] if m.has_annotation("default") \
            else None
        fields.append((msg_type(m.type), m.name, default))
    constants = [(msg_type(c.type), c.name, c.value) for c in msg.constants]
    return fields, constants


def compare(name, ref, fields, constants):
    """Every difference between the reference and the parsed IDL, as readable lines."""
    errors = []
    ref_fields = [(f[0], f[1], f[2] if len(f) > 2 else None) for f in ref["fields"]]
    for i in range(max(len(ref_fields), len(fields))):
        want = ref_fields[i] if i < len(ref_fields) else None
        got = fields[i] if i < len(fields) else None
        if want is None:
            errors.append(f"{name}: extra field #{i} '{got[1]}' ({got[0]}) not in ROS 2")
        elif got is None:
            errors.append(f"{name}: missing field #{i} '{want[1]}' (ROS 2 type {want[0]})")
        elif want[1] != got[1]:
            errors.append(f"{name}: field #{i} is '{got[1]}' ({got[0]}), ROS 2 has "
                          f"'{want[1]}' ({want[0]})")
        elif want[0] != got[0]:
            errors.append(f"{name}: field '{want[1]}' has type {got[0]}, ROS 2 has {want[0]}")
        elif want[2] is not None and (got[2] is None or float(got[2]) != float(want[2])):
            errors.append(f"{name}: field '{want[1]}' default {got[2]}, ROS 2 has {want[2]}")
        elif want[2] is None and got[2] is not None:
            errors.append(f"{name}: field '{want[1]}' has default {got[2]}, ROS 2 has none")
    want_c = {c[1]: (c[0], c[2]) for c in ref.get("constants", [])}
    got_c = {c[1]: (c[0], c[2]) for c in constants}
    for cname in sorted(set(want_c) | set(got_c)):
        if cname not in got_c:
            errors.append(f"{name}: missing constant {cname} (ROS 2 {want_c[cname]})")
        elif cname not in want_c:
            errors.append(f"{name}: extra constant {cname} {got_c[cname]} not in ROS 2")
        elif want_c[cname][0] != got_c[cname][0] or \
                int(want_c[cname][1]) != int(got_c[cname][1]):
            errors.append(f"{name}: constant {cname} is {got_c[cname]}, ROS 2 has "
                          f"{want_c[cname]}")
    return errors


def check_tree(root):
    """All differences over the whole reference table, plus standard IDL files it lacks."""
    errors = []
    for name, ref in REFERENCE.items():
        try:
            fields, constants = parsed(root, name)
        except Exception as e:  # noqa: BLE001 - a file that does not parse is a difference
            errors.append(f"{name}: {type(e).__name__}: {e}")
            continue
        errors += compare(name, ref, fields, constants)
    # Every standard message under idl/ must be in the table (trustfly_msgs is ours).
    for path in sorted(pathlib.Path(root).glob("*/msg/*.idl")):
        pkg, typ = path.parts[-3], path.stem
        if pkg != "trustfly_msgs" and f"{pkg}/{typ}" not in REFERENCE:
            errors.append(f"{pkg}/{typ}: standard IDL without a ROS 2 reference in the table")
    return errors


def negative_controls(root):
    """Each mutation of a copy of idl/ must be reported by check_tree; returns failures."""
    mutations = [
        # (file, old text, new text, substring the report must contain)
        ("sensor_msgs/msg/PointField.idl", "uint32 offset;", "uint16 offset;",
         "field 'offset' has type uint16, ROS 2 has uint32"),
        ("geometry_msgs/msg/PoseWithCovariance.idl", "covariance[36]", "covariance[35]",
         "float64[35]"),
        ("geometry_msgs/msg/Quaternion.idl", "(value=1.0)", "(value=0.0)", "default"),
    ]
    failures = []
    for rel, old, new, expect in mutations:
        with tempfile.TemporaryDirectory() as tmp:
            copy = pathlib.Path(tmp) / "idl"
            shutil.copytree(root, copy)
            target = copy / rel
            text = target.read_text()
            if old not in text:
                failures.append(f"negative control {rel}: '{old}' not found to mutate")
                continue
            target.write_text(text.replace(old, new, 1))
            errors = check_tree(copy)
            if not any(expect in e for e in errors):
                failures.append(f"negative control {rel} ('{old}' -> '{new}') was not caught: "
                                f"{errors}")
            else:
                print(f"ok   negative control {rel}: {[e for e in errors if expect in e][0]}")
    return failures


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    root = pathlib.Path(sys.argv[1])
    errors = check_tree(root)
    for e in errors:
        print(f"FAIL {e}")
    if not errors:
        print(f"ok   {len(REFERENCE)} standard messages match their ROS 2 definitions")
    failures = negative_controls(root)
    for f in failures:
        print(f"FAIL {f}")
    return 1 if errors or failures else 0


if __name__ == "__main__":
    sys.exit(main())
