# Runs a command line and checks it (ctest helper, `cmake -P`).
#   CMD           the command as a ;-list
#   EXPECT_RC     the exit code, or NONZERO
#   EXPECT_REGEX  (optional) must match stdout + stderr
#   MAX_RESIDUAL  (optional) the printed "max position residual: <x> m" must be below this [m]
execute_process(COMMAND ${CMD} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(all "${out}${err}")
string(REPLACE ";" " " cmd_text "${CMD}")
if(EXPECT_RC STREQUAL "NONZERO")
  if(rc EQUAL 0)
    message(FATAL_ERROR "expected a non-zero exit code from: ${cmd_text}\n${all}")
  endif()
elseif(NOT rc EQUAL EXPECT_RC)
  message(FATAL_ERROR "exit code ${rc}, expected ${EXPECT_RC}: ${cmd_text}\n${all}")
endif()
if(DEFINED EXPECT_REGEX AND NOT all MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "output does not match '${EXPECT_REGEX}': ${cmd_text}\n${all}")
endif()
if(DEFINED MAX_RESIDUAL)
  if(NOT out MATCHES "max position residual: ([0-9.eE+-]+) m")
    message(FATAL_ERROR "no 'max position residual' line: ${cmd_text}\n${all}")
  endif()
  set(residual "${CMAKE_MATCH_1}")
  # CMake's math() has no floating point: compare in scientific notation via the exponent and mantissa.
  if(NOT residual MATCHES "^([0-9.]+)[eE]([+-][0-9]+)$")
    message(FATAL_ERROR "unexpected residual format '${residual}'")
  endif()
  set(mant "${CMAKE_MATCH_1}")
  set(expo "${CMAKE_MATCH_2}")
  string(REGEX REPLACE "^\\+" "" expo "${expo}")
  # residual < 1e-3 m  <=>  exponent <= -4, or exponent == -3 is already >= 1e-3 (mantissa >= 1).
  if(NOT MAX_RESIDUAL STREQUAL "1e-3")
    message(FATAL_ERROR "check_cli.cmake only compares against MAX_RESIDUAL=1e-3")
  endif()
  if(NOT mant MATCHES "^0(\\.0*)?$" AND expo GREATER -4)
    message(FATAL_ERROR "max position residual ${residual} m is not below 1 mm: ${cmd_text}\n${all}")
  endif()
  message(STATUS "max position residual ${residual} m")
endif()
