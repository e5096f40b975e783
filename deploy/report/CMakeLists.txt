# toro_report (summary.json) and its plotting step report.py (figures, report.html).
# The plotting step's interpreter: Debian's python3 (python3-numpy, python3-matplotlib from
# deploy/install_deps.sh) rather than whatever python3 comes first on PATH; TORO_PYTHON overrides it at
# run time.
find_program(TORO_REPORT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT TORO_REPORT_PYTHON)
  find_program(TORO_REPORT_PYTHON NAMES python3)
endif()
if(NOT TORO_REPORT_PYTHON)
  message(WARNING "toro_report: no python3 found; set TORO_PYTHON at run time for the figures")
  set(TORO_REPORT_PYTHON python3)
endif()

add_executable(toro_report main.cpp)
target_link_libraries(toro_report PRIVATE toro_wbc toro_model)
target_compile_definitions(toro_report PRIVATE TORO_REPORT_PYTHON="${TORO_REPORT_PYTHON}"
                                               TORO_REPORT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/report.py"
                                               TORO_URDF_PATH="${TORO_URDF_PATH}")
toro_set_warnings(toro_report)

if(TORO_BUILD_TESTS)
  # The figures and report.html on a small recorded run; the missing-matplotlib and missing-Python cases.
  add_test(NAME toro_report_test
           COMMAND ${TORO_REPORT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_report.py $<TARGET_FILE:toro_report>
                   ${TORO_SOURCE_DIR}/test/fixtures/report_wall_run ${TORO_WBC_CONFIG_DIR}/wall.yaml)
  set_tests_properties(toro_report_test PROPERTIES TIMEOUT 600 LABELS report)
endif()
