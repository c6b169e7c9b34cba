include(GoogleTest)
add_executable(ringjump_tests
  test_geometry.cpp
  test_cyclic_band.cpp
  test_bending.cpp
  test_ground.cpp
  test_contact_law.cpp
  test_velocity_stage.cpp
  test_integrator.cpp
  test_simulate.cpp
  test_shapes.cpp
  test_problem.cpp
  test_stress.cpp
  test_cmaes.cpp
  test_optim.cpp
  test_calibration.cpp
  test_sensitivity_methods.cpp
  test_sensitivity.cpp
  test_robust.cpp
  test_threads.cpp)
target_link_libraries(ringjump_tests PRIVATE ringjump_sim ringjump_optim GTest::gtest_main OpenMP::OpenMP_CXX
  ringjump_warnings)
# The paper's data as shared with the project (a copy sits beside every clone, CI's too).
target_compile_definitions(ringjump_tests PRIVATE
  RINGJUMP_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
gtest_discover_tests(ringjump_tests DISCOVERY_TIMEOUT 60)

add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:ringjump>)
set_tests_properties(cli PROPERTIES TIMEOUT 900)

# The installed package, used by an outside project.
add_test(NAME package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_BINARY_DIR}
  ${PROJECT_SOURCE_DIR} $<TARGET_FILE:ringjump>)
set_tests_properties(package PROPERTIES TIMEOUT 300)

# The Python module's tests (pytest), against this build's module and program.
add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q ${PROJECT_SOURCE_DIR}/python/tests
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(python PROPERTIES TIMEOUT 300 ENVIRONMENT
  "PYTHONPATH=${PROJECT_BINARY_DIR}/python;RINGJUMP_BIN=$<TARGET_FILE:ringjump>")
