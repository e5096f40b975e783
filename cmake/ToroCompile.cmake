# toro_set_warnings(target): the project's warning set, applied to every target it owns.
function(toro_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

# toro_add_subdirs(): add every immediate subfolder that has a CMakeLists.txt, in sorted order.
# Folders listed (relative to the repository root) in the cache variable TORO_SKIP_DIRS are left out,
# e.g. -DTORO_SKIP_DIRS="hw_bridge/canopen;common/model" to build a subset.
set(TORO_SKIP_DIRS "" CACHE STRING "Component folders (relative to the repo root) not to build")
macro(toro_add_subdirs)
  file(GLOB _toro_children RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
  list(SORT _toro_children)
  foreach(_child ${_toro_children})
    file(RELATIVE_PATH _toro_rel ${TORO_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${_child})
    if(_toro_rel IN_LIST TORO_SKIP_DIRS)
      message(STATUS "toro: skipping ${_toro_rel} (TORO_SKIP_DIRS)")
    elseif(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_child} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_child}/CMakeLists.txt)
      add_subdirectory(${_child})
    endif()
  endforeach()
endmacro()

# toro_add_gtest(name SOURCES ... LIBS ... [TIMEOUT s] [LABELS ...] [SERIAL]): a GoogleTest executable
# registered with ctest; SERIAL tests (multi-process ones) never run beside other tests.
function(toro_add_gtest name)
  cmake_parse_arguments(ARG "SERIAL" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  toro_set_warnings(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set(_serial FALSE)
  if(ARG_SERIAL)
    set(_serial TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_PREFIX "${name}."
                       PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}" RUN_SERIAL ${_serial})
endfunction()

# toro_add_service_node(NAME LIBRARY lib [DEFINITIONS d...]): the thin node of a service — its one
# conversion unit node/convert.cpp as library toro_NAME_convert (linked by the node and by the tests), and
# the executable NAME from node/main.cpp.
function(toro_add_service_node name)
  cmake_parse_arguments(ARG "" "LIBRARY" "DEFINITIONS" ${ARGN})
  add_library(toro_${name}_convert STATIC node/convert.cpp)
  target_include_directories(toro_${name}_convert PUBLIC node)
  target_link_libraries(toro_${name}_convert PUBLIC ${ARG_LIBRARY} toro_node toro_recording)
  toro_set_warnings(toro_${name}_convert)
  add_executable(${name} node/main.cpp)
  target_link_libraries(${name} PRIVATE toro_${name}_convert)
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINITIONS})
  toro_set_warnings(${name})
endfunction()
