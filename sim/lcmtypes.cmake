# C++ and Python bindings of sim/lcmtypes/*.lcm, generated at build time by lcm-gen.
#   C++:    ${CMAKE_BINARY_DIR}/lcmtypes/cpp/insole/<type>.hpp   (target insole_lcmtypes)
#   Python: ${CMAKE_BINARY_DIR}/lcmtypes/python/insole/          (used by tools/py)
# Only the header-only <lcm/lcm_coretypes.h> is needed; nothing links liblcm. The C++ string
# decode is hardened after generation (tools/cmake/lcm_harden.cmake: a length prefix below 1).

find_program(LCM_GEN_EXECUTABLE lcm-gen REQUIRED)
find_path(LCM_CORETYPES_INCLUDE_DIR lcm/lcm_coretypes.h REQUIRED)

file(GLOB INSOLE_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lcmtypes/*.lcm)
list(SORT INSOLE_LCM_FILES)

set(INSOLE_LCM_CPP_DIR ${CMAKE_BINARY_DIR}/lcmtypes/cpp)
set(INSOLE_LCM_PY_DIR ${CMAKE_BINARY_DIR}/lcmtypes/python)

set(_lcm_outputs ${INSOLE_LCM_PY_DIR}/insole/__init__.py)
foreach(_lcm ${INSOLE_LCM_FILES})
  get_filename_component(_type ${_lcm} NAME_WE)
  list(APPEND _lcm_outputs
    ${INSOLE_LCM_CPP_DIR}/insole/${_type}.hpp
    ${INSOLE_LCM_PY_DIR}/insole/${_type}.py)
endforeach()

# One lcm-gen run for all files: the Python package __init__.py lists every type. The output
# folder is wiped first so a removed or renamed .lcm leaves no stale binding behind.
add_custom_command(
  OUTPUT ${_lcm_outputs}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${INSOLE_LCM_CPP_DIR}/insole ${INSOLE_LCM_PY_DIR}/insole
  COMMAND ${CMAKE_COMMAND} -E make_directory ${INSOLE_LCM_CPP_DIR} ${INSOLE_LCM_PY_DIR}
  COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-std c++11 --cpp-hpath ${INSOLE_LCM_CPP_DIR}
          --python --ppath ${INSOLE_LCM_PY_DIR} ${INSOLE_LCM_FILES}
  COMMAND ${CMAKE_COMMAND} -DDIR=${INSOLE_LCM_CPP_DIR}/insole -P ${PROJECT_SOURCE_DIR}/tools/cmake/lcm_harden.cmake
  DEPENDS ${INSOLE_LCM_FILES} ${PROJECT_SOURCE_DIR}/tools/cmake/lcm_harden.cmake
  COMMENT "lcm-gen: C++ and Python bindings of sim/lcmtypes"
  VERBATIM)
add_custom_target(insole_lcmtypes_generate ALL DEPENDS ${_lcm_outputs})

add_library(insole_lcmtypes INTERFACE)
# SYSTEM: the generated code is not ours and would trip our warning set.
target_include_directories(insole_lcmtypes SYSTEM INTERFACE
  ${INSOLE_LCM_CPP_DIR} ${LCM_CORETYPES_INCLUDE_DIR})
add_dependencies(insole_lcmtypes insole_lcmtypes_generate)
