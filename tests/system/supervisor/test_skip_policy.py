#!/usr/bin/env python3
"""No test disappears silently: `orchestration/trustfly test` reads CTest's JUnit report, counts
the tests that were skipped (SKIP_RETURN_CODE) or disabled, and in CI (CI=true) fails unless
each one is on tests/ci_skip_allowlist.txt. This drives that policy on a real CTest run of a
scratch project with one passing, one skipped and one disabled test."""
import os
import re
import subprocess
import sys
import tempfile
from importlib.machinery import SourceFileLoader

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
trustfly = SourceFileLoader("trustfly_cli", os.path.join(ROOT, "orchestration", "trustfly")).load_module()

failures = []


def expect(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


with tempfile.TemporaryDirectory() as work:
    src, build = os.path.join(work, "src"), os.path.join(work, "build")
    os.makedirs(src)
    with open(os.path.join(src, "CMakeLists.txt"), "w") as f:
        f.write("""cmake_minimum_required(VERSION 3.16)
project(skips NONE)
enable_testing()
add_test(NAME passes COMMAND true)
add_test(NAME skips_itself COMMAND sh -c "exit 77")
set_tests_properties(skips_itself PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME is_disabled COMMAND true)
set_tests_properties(is_disabled PROPERTIES DISABLED TRUE)
""")
    subprocess.run(["cmake", "-S", src, "-B", build], check=True, stdout=subprocess.DEVNULL)
    allow = os.path.join(work, "allow.txt")
    trustfly.SKIP_ALLOWLIST = allow

    def run_ctest(ci, allowed):
        with open(allow, "w") as f:
            f.write("# scratch allow-list\n" + "".join(f"{n}  # reason\n" for n in allowed))
        os.environ["CI"] = "true" if ci else "false"
        return trustfly.ctest(build)

    junit = os.path.join(build, "Testing", "trustfly-junit.xml")
    expect(run_ctest(ci=False, allowed=[]) == 0, "outside CI a skipped test does not fail the run")
    expect(sorted(trustfly.skipped_tests(junit)) == ["is_disabled", "skips_itself"],
           "the JUnit report names the skipped and the disabled test, not the passing one")
    expect(run_ctest(ci=True, allowed=[]) != 0, "in CI an unlisted skipped test fails the run")
    expect(run_ctest(ci=True, allowed=["skips_itself"]) != 0,
           "in CI a disabled test not on the list fails the run too")
    expect(run_ctest(ci=True, allowed=["skips_itself", "is_disabled"]) == 0,
           "in CI the run passes when every skipped test is on the list")

# The committed list parses, and every name on it is a test CTest knows in this build.
trustfly.SKIP_ALLOWLIST = os.path.join(ROOT, "tests", "ci_skip_allowlist.txt")
listed = trustfly.skip_allowlist()
expect(len(listed) >= 1, "tests/ci_skip_allowlist.txt parses")
if len(sys.argv) > 1:
    known = subprocess.run(["ctest", "--test-dir", sys.argv[1], "-N"], capture_output=True,
                           text=True).stdout
    for name in sorted(listed):
        expect(re.search(rf": {re.escape(name)}( \(Disabled\))?$", known, re.M) is not None,
               f"allow-listed {name} is a test of this build")

sys.exit(1 if failures else 0)
