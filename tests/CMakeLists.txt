include(GoogleTest)
add_executable(ringjump_tests
  test_geometry.cpp
  test_cyclic_band.cpp
  test_bending.cpp
  test_integrator.cpp
  test_simulate.cpp)
target_link_libraries(ringjump_tests PRIVATE ringjump_sim GTest::gtest_main ringjump_warnings)
gtest_discover_tests(ringjump_tests DISCOVERY_TIMEOUT 60)

add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:ringjump>)
set_tests_properties(cli PROPERTIES TIMEOUT 300)
