# Unit tests of the experiment report (orchestration/report, Python 3): paired statistics and
# the bootstrap, Table 3 cells, pairing by (pilot, seed) per cell, diagnostics, the coupling
# sensitivity, figures, the report CLIs' exit codes and `trustfly experiment` (grid, --report)
# with a stand-in mission binary, on synthetic experiment folders.
# Debian's interpreter on purpose: it carries python3-numpy/-matplotlib/-yaml (a pyenv shim on
# PATH may hide them). One CTest test per TestCase class keeps each well under 20 s.
set(_report_python /usr/bin/python3)
if(NOT EXISTS ${_report_python})
  message(STATUS "tests/unit/report: ${_report_python} not found, report tests not added")
  return()
endif()
foreach(_case StatsTest BootstrapTest ExperimentReportTest PairingTest OldFlightsCsvTest
              SensitivityTest DegradedInputTest SharedForestTest FlightReportTest
              ExperimentCliTest)
  add_test(NAME test_report.${_case}
           COMMAND ${_report_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_report.py ${_case})
  # No bytecode in the source tree; matplotlib's font cache in the build tree.
  set_tests_properties(test_report.${_case} PROPERTIES
    LABELS unit
    TIMEOUT 90
    ENVIRONMENT
      "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig")
endforeach()
