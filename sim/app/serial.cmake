# The board-to-host serial link on the host (issue 8): `insole record --serial`, `insole live
# --serial`, the test helper insole_link_tool, and their tests. Included from
# sim/app/CMakeLists.txt after lcm_tests.cmake (the insole target and liblcm exist).
target_sources(insole PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/serial_host.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cmd_record.cpp)

add_executable(insole_link_tool ${CMAKE_CURRENT_LIST_DIR}/link_tool.cpp)
target_link_libraries(insole_link_tool PRIVATE insole_app_common insole_protocol insole_recording insole_world
  util insole_warnings)
