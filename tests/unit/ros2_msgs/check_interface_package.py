#!/usr/bin/python3
"""idl/trustfly_msgs as a ROS 2 interface package: package.xml is format 3, ament_cmake, a
member of rosidl_interface_packages, and depends on every package the IDL files include;
CMakeLists.txt hands rosidl_generate_interfaces exactly the IDL files of msg/, with those
packages as DEPENDENCIES. Negative controls: a missing file and a missing dependency are caught.

    check_interface_package.py PACKAGE_DIR
"""
import pathlib
import re
import sys
import xml.etree.ElementTree as ET


def included_packages(msg_dir):
    """ROS packages named by the #include lines of the package's IDL files (itself excluded)."""
    pkgs = set()
    for idl in msg_dir.glob("*.idl"):
        for m in re.finditer(r'#include\s+"([^/"]+)/msg/[^"]+\.idl"', idl.read_text()):
            pkgs.add(m.group(1))
    pkgs.discard("trustfly_msgs")
    return pkgs


def check(package_xml_text, cmake_text, idl_files, needed):
    """Every problem found, as readable lines."""
    errors = []
    root = ET.fromstring(package_xml_text)
    if root.tag != "package" or root.get("format") != "3":
        errors.append("package.xml: not <package format=\"3\">")
    if root.findtext("name") != "trustfly_msgs":
        errors.append(f"package.xml: name is {root.findtext('name')!r}, not 'trustfly_msgs'")
    if root.findtext("export/build_type") != "ament_cmake":
        errors.append("package.xml: export/build_type is not ament_cmake")
    tools = {e.text for e in root.findall("buildtool_depend")}
    for tool in ("ament_cmake", "rosidl_default_generators"):
        if tool not in tools:
            errors.append(f"package.xml: missing <buildtool_depend>{tool}")
    if "rosidl_default_runtime" not in {e.text for e in root.findall("exec_depend")}:
        errors.append("package.xml: missing <exec_depend>rosidl_default_runtime")
    if "rosidl_interface_packages" not in {e.text for e in root.findall("member_of_group")}:
        errors.append("package.xml: not a member_of_group rosidl_interface_packages")
    depends = {e.text for tag in ("depend", "build_depend") for e in root.findall(tag)}
    for pkg in sorted(needed - depends):
        errors.append(f"package.xml: IDL includes {pkg} but it is not a <depend>")

    m = re.search(r"rosidl_generate_interfaces\(\s*\$\{PROJECT_NAME\}(.*?)\)", cmake_text, re.S)
    if not m:
        return errors + ["CMakeLists.txt: no rosidl_generate_interfaces(${PROJECT_NAME} ...)"]
    body = m.group(1)
    listed, _, deps = body.partition("DEPENDENCIES")
    listed = set(re.findall(r'"?(msg/[A-Za-z0-9_]+\.idl)"?', listed))
    wanted = {f"msg/{name}" for name in idl_files}
    for f in sorted(wanted - listed):
        errors.append(f"CMakeLists.txt: {f} is not passed to rosidl_generate_interfaces")
    for f in sorted(listed - wanted):
        errors.append(f"CMakeLists.txt: {f} is listed but does not exist")
    dep_list = set(deps.split())
    for pkg in sorted(needed - dep_list):
        errors.append(f"CMakeLists.txt: {pkg} is missing from DEPENDENCIES")
    for pkg in sorted(dep_list):
        if not re.search(rf"find_package\(\s*{pkg}\s+REQUIRED\s*\)", cmake_text):
            errors.append(f"CMakeLists.txt: DEPENDENCIES {pkg} without find_package({pkg})")
    for call in ("find_package(ament_cmake REQUIRED)",
                 "find_package(rosidl_default_generators REQUIRED)", "ament_package()"):
        if call not in cmake_text:
            errors.append(f"CMakeLists.txt: missing {call}")
    return errors


def main():
    pkg = pathlib.Path(sys.argv[1])
    xml_text = (pkg / "package.xml").read_text()
    cmake_text = (pkg / "CMakeLists.txt").read_text()
    idl_files = sorted(p.name for p in (pkg / "msg").glob("*.idl"))
    needed = included_packages(pkg / "msg")
    failed = 0
    errors = check(xml_text, cmake_text, idl_files, needed)
    for e in errors:
        print(f"FAIL {e}")
    failed += len(errors)
    if not errors:
        print(f"ok   {len(idl_files)} IDL files, dependencies {sorted(needed)}")
    # Negative controls: one IDL file more than listed, one dependency less.
    controls = [
        ("an IDL file not listed", xml_text, cmake_text, idl_files + ["Extra.idl"], needed,
         "msg/Extra.idl is not passed"),
        ("a dependency not declared", xml_text.replace("<depend>geometry_msgs</depend>", ""),
         cmake_text.replace(" geometry_msgs std_msgs", " std_msgs"), idl_files,
         needed | {"geometry_msgs"}, "geometry_msgs"),
    ]
    for what, x, c, files, deps, expect in controls:
        errs = check(x, c, files, deps)
        if any(expect in e for e in errs):
            print(f"ok   negative control caught {what}")
        else:
            print(f"FAIL negative control: {what} was not caught ({errs})")
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
