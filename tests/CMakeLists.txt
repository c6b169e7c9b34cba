include(GoogleTest)
add_executable(ringjump_tests
  test_geometry.cpp
  test_outline.cpp
  test_cyclic_band.cpp
  test_bending.cpp
  test_ground.cpp
  test_contact_law.cpp
  test_velocity_stage.cpp
  test_self_contact.cpp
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
  test_threads.cpp
  test_posterior.cpp
  test_batch.cpp
  test_ring.cpp
  test_nonuniform.cpp)
target_link_libraries(ringjump_tests PRIVATE ringjump_sim ringjump_optim GTest::gtest_main OpenMP::OpenMP_CXX
  ringjump_warnings)
# The paper's data as shared with the project (a copy sits beside every clone, CI's too).
target_compile_definitions(ringjump_tests PRIVATE
  RINGJUMP_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  RINGJUMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(ringjump_tests DISCOVERY_TIMEOUT 60)

# The house's layer rules (tests/layer_check.py): no include upward, no module cycle, each
# library only in its rooms.
add_test(NAME layers COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layer_check.py
  ${PROJECT_SOURCE_DIR})

add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:ringjump>)
set_tests_properties(cli PROPERTIES TIMEOUT 900)

# The program's batches over 2 MPI ranks give the numbers of one process (tests/mpi_test.sh),
# and a failing item an error that names its rank; skipped in a build without MPI.
if(RINGJUMP_MPI)
  add_executable(ringjump_batch_check batch_check.cpp)
  target_link_libraries(ringjump_batch_check PRIVATE ringjump_optim ringjump_warnings)
  add_test(NAME mpi COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.sh $<TARGET_FILE:ringjump>
    $<TARGET_FILE:ringjump_batch_check> ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi PROPERTIES TIMEOUT 300)
else()
  add_test(NAME mpi COMMAND sh -c "echo 'mpi: skipped: built without MPI (install libopenmpi-dev and openmpi-bin, then configure again)'; exit 77")
  set_tests_properties(mpi PROPERTIES SKIP_RETURN_CODE 77)
endif()

# The installed package, used by an outside project.
add_test(NAME package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_BINARY_DIR}
  ${PROJECT_SOURCE_DIR} $<TARGET_FILE:ringjump>)
set_tests_properties(package PROPERTIES TIMEOUT 300)

# pip install of the tree into a venv (README's install section), used from outside the tree.
# Not in the sanitizer build: pip builds its own, uninstrumented copy.
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize=address")
  add_test(NAME pip COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pip_test.sh ${PROJECT_SOURCE_DIR}
    $<TARGET_FILE:ringjump>)
  set_tests_properties(pip PROPERTIES TIMEOUT 900)
endif()

# The Python module's tests (pytest), against this build's module and program.
add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q ${PROJECT_SOURCE_DIR}/python/tests
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(python PROPERTIES TIMEOUT 300 ENVIRONMENT
  "PYTHONPATH=${PROJECT_BINARY_DIR}/python;RINGJUMP_BIN=$<TARGET_FILE:ringjump>")

# The sanitizer build (tools/test --sanitize): the uninstrumented Python interpreter gets the
# sanitizer runtimes preloaded and no leak check (it keeps its objects at exit); the outside
# project of the package test is built with the same flags, or it could not link.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=address")
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
    OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so
    OUTPUT_VARIABLE ubsan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  set_property(TEST python APPEND PROPERTY ENVIRONMENT
    "LD_PRELOAD=${asan_runtime}:${ubsan_runtime}" "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  set_property(TEST package APPEND PROPERTY ENVIRONMENT
    "CXXFLAGS=${CMAKE_CXX_FLAGS}" "LDFLAGS=${CMAKE_EXE_LINKER_FLAGS}")
endif()

# The fuzz targets of the readers (tests/fuzz/README.md).
add_subdirectory(fuzz)
