# The navigation core: pure numerics, no I/O, no heap after construction, no exceptions, no RTTI.
add_library(insole_nav STATIC src/navigator.cpp src/navigator_heading.cpp src/array_fusion.cpp)
# strict_instantiations.cpp compiles every class template of the core in both precisions under the
# strict warnings (issue 7). It is a compile-time check, so the sanitizer build, which runs the same
# code through the tests, skips it (with navigator.cpp it is the slowest unit under ASan).
if(NOT INSOLE_SANITIZE)
  target_sources(insole_nav PRIVATE src/strict_instantiations.cpp)
endif()
target_include_directories(insole_nav PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(insole_nav PUBLIC Eigen3::Eigen PRIVATE insole_warnings)
target_compile_options(insole_nav PRIVATE
  -fno-exceptions -fno-rtti
  -Wconversion -Wdouble-promotion -Wsign-conversion)
# Eigen must not assert through exceptions or allocate behind our back in fixed-size code.
target_compile_definitions(insole_nav PUBLIC EIGEN_NO_AUTOMATIC_RESIZING EIGEN_MPL2_ONLY)
# On the Cortex-M4 the core is the hot code: -O3 -funroll-loops unrolls the fixed-size loops of
# the covariance predict, the updates and the array fusion (see INSOLE_NAV_HOT_FLAGS in
# firmware/boards/stm32f405/flags.cmake); the rest of an image stays at -O2 for size.
if(INSOLE_NAV_HOT_FLAGS)
  separate_arguments(_nav_hot UNIX_COMMAND "${INSOLE_NAV_HOT_FLAGS}")
  target_compile_options(insole_nav PRIVATE ${_nav_hot})
endif()

# clang-tidy on the core (issue 7): the strict-instantiation unit covers every header in both
# precisions, navigator.cpp the rest; any finding fails (label lint, only when clang-tidy exists).
find_program(INSOLE_CLANG_TIDY NAMES clang-tidy clang-tidy-14)
if(INSOLE_CLANG_TIDY AND CMAKE_EXPORT_COMPILE_COMMANDS AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME tidy_nav COMMAND ${PROJECT_SOURCE_DIR}/tools/tidy --build ${CMAKE_BINARY_DIR} --strict
           ${CMAKE_CURRENT_SOURCE_DIR}/src/strict_instantiations.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/navigator.cpp
           ${CMAKE_CURRENT_SOURCE_DIR}/src/navigator_heading.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/array_fusion.cpp)
  set_tests_properties(tidy_nav PROPERTIES LABELS lint TIMEOUT 900)
endif()
