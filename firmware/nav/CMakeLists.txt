# The navigation core: pure numerics, no I/O, no heap after construction, no exceptions, no RTTI.
#
# Its sources are compiled once per variant, each variant a static library made by
# insole_nav_variant() below; a binary links exactly one of them (CMake refuses to generate a
# binary that gets two, see INSOLE_NAV_VARIANT), so which navigator it runs never depends on link
# order. Libraries that only need the core's types (firmware/protocol, the board app's headers)
# link insole_nav_headers and leave the choice to the binary.
#   insole_nav           the product's core: every host tool and test, the heel image and the
#                        QEMU images but the benchmark one
#   insole_nav_profiled  cross build: the core's stage hooks compiled in (INSOLE_NAV_PROFILE=1,
#                        insole/nav/profile.hpp), for insole_fw_qemu_bench (tests/qemu)
#   insole_nav_scalar    host: the Cortex-M4's numerics, no FMA contraction and no SIMD (the M4F has
#                        none), so the host float build does the same operations in the same order
#                        as the image; for insole_replay_ref, the QEMU replay's reference
#   insole_nav_nomalloc  host: EIGEN_RUNTIME_NO_MALLOC and eigen_assert live, so Eigen's heap check
#                        runs inside the navigator itself (test_replay_core; not in a sanitizer
#                        build, where ASan owns the heap)
# The variants but insole_nav are EXCLUDE_FROM_ALL: built when a binary links them.

add_library(insole_nav_headers INTERFACE)
target_include_directories(insole_nav_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(insole_nav_headers INTERFACE Eigen3::Eigen)
# Eigen must not assert through exceptions or allocate behind our back in fixed-size code.
target_compile_definitions(insole_nav_headers INTERFACE EIGEN_NO_AUTOMATIC_RESIZING EIGEN_MPL2_ONLY)

# insole_nav_variant(NAME [STRICT] [HOT] [EXCLUDE_FROM_ALL] [DEFINITIONS D...] [OPTIONS O...])
#   STRICT       the core's strict warnings, and (but in a sanitizer build, which runs the same code
#                through the tests) strict_instantiations.cpp, which compiles every class template of
#                the core in both precisions under them (issue 7); it is a compile-time check, with
#                navigator.cpp the slowest unit under ASan
#   HOT          INSOLE_NAV_HOT_FLAGS (the cross build's -O3 -funroll-loops, see
#                firmware/boards/stm32f405/flags.cmake): the core is the hot code of an image
#   DEFINITIONS  compile definitions, PUBLIC: the binary's own code sees the same core
#   OPTIONS      compile options, PUBLIC likewise
function(insole_nav_variant name)
  cmake_parse_arguments(PARSE_ARGV 1 V "STRICT;HOT;EXCLUDE_FROM_ALL" "" "DEFINITIONS;OPTIONS")
  if(V_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "insole_nav_variant(${name}): unknown arguments ${V_UNPARSED_ARGUMENTS}")
  endif()
  set(exclude "")
  if(V_EXCLUDE_FROM_ALL)
    set(exclude EXCLUDE_FROM_ALL)
  endif()
  set(src ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/src)
  add_library(${name} STATIC ${exclude} ${src}/navigator.cpp ${src}/navigator_heading.cpp ${src}/array_fusion.cpp)
  target_link_libraries(${name} PUBLIC insole_nav_headers)
  target_compile_options(${name} PRIVATE -fno-exceptions -fno-rtti)
  if(V_STRICT)
    if(NOT INSOLE_SANITIZE)
      target_sources(${name} PRIVATE ${src}/strict_instantiations.cpp)
    endif()
    target_link_libraries(${name} PRIVATE insole_warnings)
    target_compile_options(${name} PRIVATE -Wconversion -Wdouble-promotion -Wsign-conversion)
  endif()
  if(V_HOT AND INSOLE_NAV_HOT_FLAGS)
    separate_arguments(hot UNIX_COMMAND "${INSOLE_NAV_HOT_FLAGS}")
    target_compile_options(${name} PRIVATE ${hot})
  endif()
  if(V_DEFINITIONS)
    target_compile_definitions(${name} PUBLIC ${V_DEFINITIONS})
  endif()
  if(V_OPTIONS)
    target_compile_options(${name} PUBLIC ${V_OPTIONS})
  endif()
  # One variant per binary: two on one link line is a configure error, not a silent first-wins.
  set_property(TARGET ${name} PROPERTY INTERFACE_INSOLE_NAV_VARIANT ${name})
  set_property(TARGET ${name} APPEND PROPERTY COMPATIBLE_INTERFACE_STRING INSOLE_NAV_VARIANT)
endfunction()

insole_nav_variant(insole_nav STRICT HOT)
if(NOT CMAKE_CROSSCOMPILING)
  # The host's magnetometer fits, compiled once here instead of in every tool and test that calls
  # them (insole/nav/mag_calibration.hpp); the other variants' binaries do not call them.
  target_sources(insole_nav PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/mag_fits.cpp)
  target_compile_definitions(insole_nav PUBLIC INSOLE_NAV_EXTERN_FITS)
endif()
if(CMAKE_CROSSCOMPILING)
  insole_nav_variant(insole_nav_profiled HOT EXCLUDE_FROM_ALL DEFINITIONS INSOLE_NAV_PROFILE=1)
else()
  insole_nav_variant(insole_nav_scalar EXCLUDE_FROM_ALL DEFINITIONS EIGEN_DONT_VECTORIZE OPTIONS -ffp-contract=off)
  insole_nav_variant(insole_nav_nomalloc EXCLUDE_FROM_ALL DEFINITIONS EIGEN_RUNTIME_NO_MALLOC OPTIONS -UNDEBUG)
endif()
