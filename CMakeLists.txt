cmake_minimum_required(VERSION 3.20)
project(ringjump VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# The libraries also go into the Python module, a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The fuzz build (tools/dev/fuzz, into build-fuzz/): libFuzzer programs of the readers, with every
# object instrumented for coverage, ASan and UBSan (an undefined behaviour aborts: a finding).
option(RINGJUMP_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(RINGJUMP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RINGJUMP_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++); see tools/dev/fuzz")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every dependency is a Debian package (see tools/setup).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# Debian ships the C++ API's config in its own folder; look there first.
find_package(NLopt REQUIRED CONFIG
  HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx)
find_package(Ceres REQUIRED)
find_package(OpenMP REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# MPI, optional: with it the batches of optimize, calibrate, predict and sensitivity spread over
# the ranks of mpirun or srun (optim/parallel/batch.hpp); without it the program is as it always was.
find_package(MPI COMPONENTS CXX)
option(RINGJUMP_MPI "Spread batches over MPI ranks (needs MPI's C++ bindings)" ${MPI_CXX_FOUND})
if(RINGJUMP_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "RINGJUMP_MPI is on but no MPI was found (Debian: libopenmpi-dev)")
endif()
message(STATUS "ringjump: MPI ${RINGJUMP_MPI}")
# The tests and benchmarks (off in pip's build, setup.py).
option(RINGJUMP_TESTS "Build the tests and the benchmarks" ON)
if(RINGJUMP_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
find_package(pybind11 CONFIG REQUIRED)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(ringjump_warnings INTERFACE)
target_compile_options(ringjump_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)

# The problems/ folder, embedded so presets and the paper's tables work from any folder.
file(GLOB problem_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/problems/*.json)
set(EMBEDDED_PROBLEMS "")
foreach(problem_file ${problem_files})
  file(READ ${problem_file} problem_text)
  get_filename_component(problem_name ${problem_file} NAME_WE)
  string(APPEND EMBEDDED_PROBLEMS "        {\"${problem_name}\", R\"json(${problem_text})json\"},\n")
endforeach()
configure_file(sim/io/embedded_problems.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_problems.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${problem_files})

# The version and the commit built (sim/model/version.hpp), written at every build, rewritten only
# when either changed.
add_custom_target(ringjump_version_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
    -DOUT=${CMAKE_CURRENT_BINARY_DIR}/version.cpp -DVERSION=${PROJECT_VERSION}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  COMMENT "version ${PROJECT_VERSION} and the commit")

# Every header is included by its layer, as <ringjump/sim/forces/bending.hpp>, the way an
# installed copy is (the install puts sim/ and optim/ under include/ringjump/). In the build tree
# include/ringjump is a link to the source tree, so that the same spelling works there.
set(RINGJUMP_INCLUDE_DIR ${CMAKE_CURRENT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${RINGJUMP_INCLUDE_DIR})
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${RINGJUMP_INCLUDE_DIR}/ringjump SYMBOLIC)

# The simulator, room by room from the bottom (README, "The map of the house").
add_library(ringjump_sim
  sim/model/model.cpp
  sim/model/geometry.cpp
  sim/model/cyclic_band.cpp
  sim/model/ledger.cpp
  sim/forces/bending.cpp
  sim/forces/ground.cpp
  sim/forces/contact_law.cpp
  sim/forces/constraints.cpp
  sim/forces/self_contact.cpp
  sim/step/velocity_stage.cpp
  sim/step/integrator.cpp
  sim/step/explicit_integrator.cpp
  sim/step/step_policy.cpp
  sim/shapes/profile.cpp
  sim/shapes/polygons.cpp
  sim/shapes/outline.cpp
  sim/shapes/threads.cpp
  sim/shapes/shapes.cpp
  sim/run/stop_rules.cpp
  sim/run/simulate.cpp
  sim/io/problem.cpp
  sim/io/ring.cpp
  sim/io/constants_file.cpp
  sim/io/shape_files.cpp
  sim/io/reports.cpp
  sim/io/scene.cpp
  sim/scenes/stress.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_problems.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_dependencies(ringjump_sim ringjump_version_info)
target_include_directories(ringjump_sim PUBLIC $<BUILD_INTERFACE:${RINGJUMP_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ringjump_sim PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Ceres::ceres OpenMP::OpenMP_CXX ringjump_warnings)

# The optimiser: shape objective, NLopt and CMA-ES search, problem files.
add_library(ringjump_optim
  optim/parallel/batch.cpp
  optim/calibrate/calibration.cpp
  optim/calibrate/posterior.cpp
  optim/search/objective.cpp
  optim/search/cmaes.cpp
  optim/search/search.cpp
  optim/search/optimize_problem.cpp
  optim/search/thread_fit.cpp
  optim/sensitivity/sensitivity_methods.cpp
  optim/sensitivity/sensitivity.cpp)
target_link_libraries(ringjump_optim PUBLIC ringjump_sim PRIVATE NLopt::nlopt_cxx Ceres::ceres OpenMP::OpenMP_CXX
  ringjump_warnings)
if(RINGJUMP_MPI)
  target_compile_definitions(ringjump_optim PRIVATE RINGJUMP_HAVE_MPI)
  target_link_libraries(ringjump_optim PRIVATE MPI::MPI_CXX)
endif()

add_executable(ringjump tools/cli/ringjump.cpp tools/cli/options.cpp tools/cli/constants.cpp tools/cli/simulate.cpp tools/cli/reproduce.cpp
  tools/cli/bench.cpp tools/cli/optimize.cpp tools/cli/calibrate.cpp tools/cli/render.cpp tools/cli/figures.cpp
  tools/cli/fit_threads.cpp tools/cli/sensitivity.cpp tools/cli/constants_choice.cpp tools/cli/predict.cpp)
string(TOUPPER "${CMAKE_BUILD_TYPE}" build_type_upper)
# The figure scripts the program runs, beside it as they are installed (tools/cli/figures.cpp).
set(figure_scripts tools/plots/render.py tools/plots/plot_calibration.py tools/plots/plot_reproduction.py
  tools/plots/plot_sensitivity.py tools/plots/plot_work_precision.py)
foreach(script ${figure_scripts})
  get_filename_component(script_name ${script} NAME)
  configure_file(${script} ${CMAKE_CURRENT_BINARY_DIR}/share/ringjump/${script_name} COPYONLY)
endforeach()
install(TARGETS ringjump RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${figure_scripts} DESTINATION ${CMAKE_INSTALL_DATADIR}/ringjump)
target_compile_definitions(ringjump PRIVATE
  RINGJUMP_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  RINGJUMP_BUILD_FLAGS="${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${build_type_upper}}")
target_link_libraries(ringjump PRIVATE ringjump_sim ringjump_optim CLI11::CLI11 nlohmann_json::nlohmann_json
  OpenMP::OpenMP_CXX ringjump_warnings)
if(RINGJUMP_MPI)
  target_link_libraries(ringjump PRIVATE MPI::MPI_CXX)
endif()

# The installable package: `cmake --install build --prefix P`, then find_package(ringjump) and
# ringjump::sim, ringjump::optim. The headers installed are the public ones and what they include.
set_target_properties(ringjump_sim PROPERTIES EXPORT_NAME sim)
set_target_properties(ringjump_optim PROPERTIES EXPORT_NAME optim)
add_library(ringjump::sim ALIAS ringjump_sim)
add_library(ringjump::optim ALIAS ringjump_optim)
install(TARGETS ringjump_sim ringjump_optim ringjump_warnings EXPORT ringjumpTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
# The headers by room, as the sources include them (<ringjump/sim/forces/bending.hpp>).
install(DIRECTORY sim/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ringjump/sim
  FILES_MATCHING PATTERN "*.hpp")
install(DIRECTORY optim/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ringjump/optim
  FILES_MATCHING PATTERN "*.hpp")
install(EXPORT ringjumpTargets NAMESPACE ringjump:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ringjump)
configure_package_config_file(cmake/ringjumpConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/ringjumpConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ringjump)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ringjumpConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ringjumpConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/ringjumpConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ringjump)

# The Python module `ringjump`, in build/python (PYTHONPATH=build/python).
pybind11_add_module(ringjump_python NO_EXTRAS python/module.cpp python/convert.cpp python/job.cpp
  python/bind_simulate.cpp python/bind_optimize.cpp python/bind_sensitivity.cpp python/bind_calibrate.cpp)
set_target_properties(ringjump_python PROPERTIES OUTPUT_NAME ringjump
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/python)
target_link_libraries(ringjump_python PRIVATE ringjump_sim ringjump_optim OpenMP::OpenMP_CXX)

if(RINGJUMP_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_executable(ringjump_benchmarks tools/bench/bench_kernels.cpp)
  target_link_libraries(ringjump_benchmarks PRIVATE ringjump_sim benchmark::benchmark ringjump_warnings)
endif()
