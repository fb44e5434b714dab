#!/usr/bin/python3
"""Every IDL file under idl/ must parse with ROS 2's own IDL parser (rosidl_parser, Debian's
python3-rosidl), so a ROS 2 user can build trustfly_msgs with colcon. A known-bad snippet must be
rejected too, proving the check can fail.

    check_ros2_idl.py IDL_ROOT
"""
import pathlib
import sys
import tempfile

try:
    from rosidl_parser.definition import IdlLocator
    from rosidl_parser.parser import parse_idl_file
except ImportError as e:  # pragma: no cover
    print(f"rosidl_parser not importable ({e}); run with Debian's /usr/bin/python3 and install "
          "python3-rosidl", file=sys.stderr)
    sys.exit(2)


def parse(root, rel):
    return parse_idl_file(IdlLocator(pathlib.Path(root), pathlib.Path(rel)))


def main():
    root = pathlib.Path(sys.argv[1])
    files = sorted(p.relative_to(root) for p in root.glob("*/msg/*.idl"))
    failed = 0
    for rel in files:
        try:
            content = parse(root, rel).content
            structs = [e for e in content.elements if type(e).__name__ == "Message"]
            if len(structs) != 1:
                raise ValueError(f"expected exactly one message, found {len(structs)}")
            name = structs[0].structure.namespaced_type.name
            if name != rel.stem:
                raise ValueError(f"message '{name}' does not match the file name '{rel.stem}'")
            print(f"ok   {rel}")
        except Exception as e:  # noqa: BLE001 - report every failure
            failed += 1
            print(f"FAIL {rel}: {type(e).__name__}: {e}")
    # Negative control: a member without its terminating ';' is not valid IDL.
    with tempfile.TemporaryDirectory() as tmp:
        bad = pathlib.Path(tmp) / "bad_msgs" / "msg"
        bad.mkdir(parents=True)
        (bad / "Bad.idl").write_text(
            "module bad_msgs { module msg { struct Bad { uint64 count }; }; };\n")
        try:
            parse(tmp, "bad_msgs/msg/Bad.idl")
            print("FAIL negative control: the parser accepted invalid IDL")
            failed += 1
        except Exception:  # noqa: BLE001
            print("ok   negative control rejected")
    print(f"{len(files) + 1 - failed} passed, {failed} failed")
    return 1 if failed or not files else 0


if __name__ == "__main__":
    sys.exit(main())
