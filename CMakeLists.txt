cmake_minimum_required(VERSION 3.16)
project(psfm VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Build settings
# ---------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PSFM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PSFM_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" ON)
set(PSFM_SANITIZE "" CACHE STRING "Comma-separated sanitizers, e.g. address,undefined")
# libFuzzer targets tests/fuzz/<name>_fuzz.cc (clang only; tools/run-fuzz.sh builds and runs them).
# Everything is compiled with fuzzer coverage and, unless PSFM_SANITIZE says otherwise, ASan + UBSan
# with UB made fatal; only the libraries the targets link are built (target psfm_fuzz).
option(PSFM_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(PSFM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PSFM_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(NOT PSFM_SANITIZE)
    set(PSFM_SANITIZE address,undefined)
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link -fno-sanitize-recover=all)
endif()

add_compile_options(-Wall -Wextra)
if(PSFM_SANITIZE)
  # -g1: line tables for symbolized reports at a fraction of the compile time of -g.
  add_compile_options(-fsanitize=${PSFM_SANITIZE} -fno-omit-frame-pointer -g1)
  # Eigen stops trusting malloc alignment under ASan; Debian's OpenGV was built without that
  # assumption change, so Eigen containers crossing the library boundary would be freed
  # inconsistently. Keep the same allocation path on both sides.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=${PSFM_SANITIZE})
endif()

# ---------------------------------------------------------------------------
# Dependencies: Debian 12 packages only (tools/install-deps.sh)
# ---------------------------------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d flann)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(FLANN REQUIRED IMPORTED_TARGET flann)
pkg_check_modules(OPENBLAS REQUIRED IMPORTED_TARGET openblas)
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)
pkg_check_modules(PROJ REQUIRED IMPORTED_TARGET proj)
find_path(OPENGV_INCLUDE_DIR opengv/types.hpp REQUIRED)
find_library(OPENGV_LIBRARY opengv REQUIRED)
find_path(SPECTRA_INCLUDE_DIR Spectra/SymEigsSolver.h REQUIRED)
find_package(Threads REQUIRED)
# The programs (psfm, the benchmarks) allocate through jemalloc (Debian: libjemalloc-dev): Ceres
# builds and frees a problem per bundle adjustment, hundreds of thousands of small blocks, and
# glibc's malloc spent ~8% of the mapper in malloc / free / malloc_consolidate. Two `psfm map
# --threads 1` runs at once on the 300-image block (session 18): jemalloc -12% / -13% CPU against
# glibc, tcmalloc -6% / -11%, the same iterations and model. Not with sanitizers or libFuzzer,
# which bring their own allocator; PSFM_ALLOCATOR=system keeps glibc's.
set(PSFM_ALLOCATOR "jemalloc" CACHE STRING "Allocator of the programs: jemalloc or system")
set_property(CACHE PSFM_ALLOCATOR PROPERTY STRINGS jemalloc system)
set(PSFM_ALLOCATOR_LIBS "")
if(PSFM_ALLOCATOR STREQUAL "jemalloc" AND NOT PSFM_SANITIZE AND NOT PSFM_FUZZ)
  pkg_check_modules(JEMALLOC REQUIRED IMPORTED_TARGET jemalloc)
  set(PSFM_ALLOCATOR_LIBS PkgConfig::JEMALLOC)
elseif(NOT PSFM_ALLOCATOR MATCHES "^(jemalloc|system)$")
  message(FATAL_ERROR "PSFM_ALLOCATOR must be jemalloc or system, not ${PSFM_ALLOCATOR}")
endif()

# ---------------------------------------------------------------------------
# Libraries: one per src/ folder; the link lines are the architecture.
#   core -> geometry -> features -> scene -> ba -> georef, mapper -> retrieval, parallel -> tools
#   (synth builds blocks from scene + georef only)
# ---------------------------------------------------------------------------
function(psfm_library name dir)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${dir}/*.cc)
  if(NOT srcs)  # a layer with no sources yet still links
    set(srcs ${CMAKE_CURRENT_BINARY_DIR}/empty_${name}.cc)
    file(WRITE ${srcs} "// generated: ${dir} has no sources\n")
  endif()
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${name} ${ARGN})
endfunction()

psfm_library(psfm_core core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE PkgConfig::OPENBLAS)
psfm_library(psfm_geometry geometry PUBLIC psfm_core Eigen3::Eigen Ceres::ceres
             PRIVATE ${OPENGV_LIBRARY} opencv_core opencv_calib3d)
target_include_directories(psfm_geometry PRIVATE ${OPENGV_INCLUDE_DIR})
psfm_library(psfm_features features PUBLIC psfm_geometry opencv_core
             PRIVATE PkgConfig::SQLITE3 PkgConfig::FLANN PkgConfig::OPENBLAS PkgConfig::EXIV2 TBB::tbb
                     opencv_imgproc opencv_imgcodecs opencv_features2d opencv_flann)
psfm_library(psfm_retrieval retrieval PUBLIC psfm_features PRIVATE TBB::tbb)
# The mapper layer is four libraries: scene data + model I/O, bundle adjustment,
# geo-referencing, and the incremental engine on top of them.
psfm_library(psfm_scene scene PUBLIC psfm_features psfm_geometry)
psfm_library(psfm_ba ba PUBLIC psfm_scene psfm_geometry Ceres::ceres)
psfm_library(psfm_georef georef PUBLIC psfm_ba psfm_scene psfm_geometry PRIVATE PkgConfig::PROJ)
psfm_library(psfm_mapper mapper PUBLIC psfm_ba psfm_scene psfm_geometry)
psfm_library(psfm_parallel parallel PUBLIC psfm_mapper psfm_georef psfm_retrieval nlohmann_json::nlohmann_json
             PRIVATE TBB::tbb)
target_include_directories(psfm_parallel PRIVATE ${SPECTRA_INCLUDE_DIR})
psfm_library(psfm_synth synth PUBLIC psfm_georef psfm_scene psfm_features
             PRIVATE opencv_imgproc opencv_imgcodecs TBB::tbb nlohmann_json::nlohmann_json)

# ---------------------------------------------------------------------------
# The psfm command-line program: tools/psfm_main.cc + one tools/cmd_*.cc per subcommand
# ---------------------------------------------------------------------------
file(GLOB PSFM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*.cc)
list(REMOVE_ITEM PSFM_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tools/psfm_main.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/tools/executor_mpi.cc ${CMAKE_CURRENT_SOURCE_DIR}/tools/executor_mpi_stub.cc)
# `psfm reconstruct --executor mpi` (tools/executor_mpi.cc): on when MPI (Debian: libopenmpi-dev) is found.
find_package(MPI COMPONENTS CXX QUIET)
option(PSFM_WITH_MPI "Build the MPI executor of psfm reconstruct" ${MPI_CXX_FOUND})
if(PSFM_WITH_MPI)
  find_package(MPI COMPONENTS CXX REQUIRED)
  list(APPEND PSFM_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tools/executor_mpi.cc)
else()
  list(APPEND PSFM_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tools/executor_mpi_stub.cc)
endif()
# An object library, so that the static command registrations are never dropped by the linker
# and tests/tools can link the same code.
add_library(psfm_cli OBJECT ${PSFM_CLI_SOURCES})
target_include_directories(psfm_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(psfm_cli PUBLIC psfm_parallel psfm_synth CLI11::CLI11 nlohmann_json::nlohmann_json
                      PkgConfig::PROJ TBB::tbb opencv_imgcodecs opencv_imgproc)
target_compile_definitions(psfm_cli PRIVATE PSFM_VERSION="${PROJECT_VERSION}")
if(PSFM_WITH_MPI)
  target_link_libraries(psfm_cli PUBLIC MPI::MPI_CXX)
endif()
add_executable(psfm ${CMAKE_CURRENT_SOURCE_DIR}/tools/psfm_main.cc)
target_link_libraries(psfm PRIVATE psfm_cli ${PSFM_ALLOCATOR_LIBS})

# ---------------------------------------------------------------------------
# Tests: tests/<layer>/<file>_test.cc, one executable per file, registered with ctest
# ---------------------------------------------------------------------------
if(PSFM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # Shared helpers: tests/testing/<prefix>_*.cc form one small library per prefix, linked to
  # the layer they need; a test links its own layer (plus synth for scene generators), so a
  # half-finished file in an unrelated layer never blocks another layer's tests.
  set(PSFM_TESTING_PREFIXES geometry features retrieval scene georef synth render parallel)
  set(layer_of_geometry geometry)
  set(layer_of_features features)
  set(layer_of_retrieval retrieval)
  set(layer_of_scene scene)
  set(layer_of_georef synth)  # georef_scene builds its blocks with synth
  set(layer_of_synth synth)
  set(layer_of_render synth)
  set(layer_of_parallel parallel)
  foreach(prefix ${PSFM_TESTING_PREFIXES})
    file(GLOB helper_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/testing/${prefix}_*.cc)
    if(helper_srcs)
      add_library(psfm_testing_${prefix} STATIC ${helper_srcs})
      target_include_directories(psfm_testing_${prefix} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests)
      target_link_libraries(psfm_testing_${prefix} PUBLIC psfm_${layer_of_${prefix}} GTest::gtest
                            opencv_imgcodecs opencv_imgproc opencv_calib3d opencv_features2d)
    endif()
  endforeach()
  # Which helper prefixes and libraries a test of each layer may use.
  set(test_libs_core psfm_core)
  set(test_prefixes_core "")
  set(test_libs_geometry psfm_geometry)
  set(test_prefixes_geometry geometry)
  set(test_libs_features psfm_features)
  set(test_prefixes_features geometry features)
  set(test_libs_retrieval psfm_retrieval psfm_synth)
  set(test_prefixes_retrieval geometry features retrieval)
  set(test_libs_scene psfm_scene)
  set(test_prefixes_scene geometry scene)
  set(test_libs_ba psfm_ba)
  set(test_prefixes_ba geometry scene)
  set(test_libs_georef psfm_georef)
  set(test_prefixes_georef geometry georef)
  set(test_libs_mapper psfm_mapper)
  set(test_prefixes_mapper geometry scene)
  set(test_libs_synth psfm_synth)
  set(test_prefixes_synth geometry features scene georef synth render)
  # Tests that really use a higher helper: the generators of synth.
  set(test_extra_ba_absolute_ba_test psfm_testing_georef)
  set(test_extra_mapper_incremental_mapper_test psfm_synth)
  set(test_libs_parallel psfm_parallel psfm_synth)
  set(test_prefixes_parallel ${PSFM_TESTING_PREFIXES})
  set(test_libs_tools psfm_cli psfm_parallel psfm_synth)
  set(test_prefixes_tools ${PSFM_TESTING_PREFIXES})

  file(GLOB_RECURSE PSFM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*_test.cc)
  foreach(test_src ${PSFM_TESTS})
    get_filename_component(test_name ${test_src} NAME_WE)
    get_filename_component(test_dir ${test_src} DIRECTORY)
    get_filename_component(layer ${test_dir} NAME)
    set(target ${layer}_${test_name})
    add_executable(${target} ${test_src})
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR}/src
                               ${CMAKE_CURRENT_SOURCE_DIR} ${OPENGV_INCLUDE_DIR} ${SPECTRA_INCLUDE_DIR})
    target_link_libraries(${target} PRIVATE ${test_libs_${layer}} ${test_extra_${target}} GTest::gtest_main GTest::gmock
                          PkgConfig::SQLITE3 ${OPENGV_LIBRARY} nlohmann_json::nlohmann_json
                          opencv_imgcodecs opencv_imgproc opencv_calib3d opencv_features2d)
    foreach(prefix ${test_prefixes_${layer}})
      if(TARGET psfm_testing_${prefix})
        target_link_libraries(${target} PRIVATE psfm_testing_${prefix})
      endif()
    endforeach()
    target_compile_definitions(${target} PRIVATE PSFM_BINARY_DIR="${CMAKE_BINARY_DIR}"
                               PSFM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${layer})
  endforeach()
  # Shell tests of the psfm binary: tests/tools/*_test.sh, given the binary's path.
  file(GLOB PSFM_SHELL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/tools/*_test.sh)
  foreach(test_sh ${PSFM_SHELL_TESTS})
    get_filename_component(test_name ${test_sh} NAME_WE)
    add_test(NAME tools_${test_name} COMMAND bash ${test_sh} $<TARGET_FILE:psfm>)
    # Exit 77: skipped (e.g. slurm_test.sh when Slurm cannot be started on this machine).
    set_tests_properties(tools_${test_name} PROPERTIES LABELS tools TIMEOUT 600 SKIP_RETURN_CODE 77)
  endforeach()
  # The Slurm test runs four reconstructions of a 150-image block and four of a 25-image rendered
  # survey from its images (extraction and matching as arrays) through a local Slurm (about
  # 4.5 min on 2 busy cores).
  if(TEST tools_slurm_test)
    set_tests_properties(tools_slurm_test PROPERTIES TIMEOUT 900)
  endif()
  # tests/tools/cli_test.cc runs the psfm binary itself.
  if(TARGET tools_cli_test)
    add_dependencies(tools_cli_test psfm)
  endif()
endif()

if(PSFM_FUZZ)
  add_custom_target(psfm_fuzz)
  # The library each target needs (psfm_georef, which includes scene, features and geometry).
  # The job-spec target compiles the JSON (de)serialisation alone rather than all of psfm_parallel.
  set(fuzz_sources_job_json ${CMAKE_CURRENT_SOURCE_DIR}/src/parallel/jobs_json.cc)
  file(GLOB PSFM_FUZZERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/*_fuzz.cc)
  foreach(fuzz_src ${PSFM_FUZZERS})
    get_filename_component(fuzz_target ${fuzz_src} NAME_WE)
    string(REGEX REPLACE "_fuzz$" "" fuzz_name ${fuzz_target})
    add_executable(${fuzz_target} ${fuzz_src} ${fuzz_sources_${fuzz_name}})
    target_include_directories(${fuzz_target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(${fuzz_target} PRIVATE psfm_mapper psfm_georef PkgConfig::SQLITE3 nlohmann_json::nlohmann_json)
    target_link_options(${fuzz_target} PRIVATE -fsanitize=fuzzer)
    add_dependencies(psfm_fuzz ${fuzz_target})
  endforeach()
endif()

if(PSFM_BUILD_BENCH)
  find_package(benchmark QUIET)
  file(GLOB PSFM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cc)
  if(benchmark_FOUND)
    foreach(bench_src ${PSFM_BENCH_SOURCES})
      get_filename_component(bench_name ${bench_src} NAME_WE)
      add_executable(${bench_name} ${bench_src})
      target_link_libraries(${bench_name} PRIVATE psfm_parallel psfm_synth benchmark::benchmark ${PSFM_ALLOCATOR_LIBS})
    endforeach()
    # FAISS (Debian libfaiss-dev, tools/install-deps.sh --bench) is an optional candidate engine
    # of bench/matcher_engines_bench.cc only; psfm itself does not link it.
    find_package(OpenMP QUIET)
    if(OpenMP_CXX_FOUND)
      find_package(faiss QUIET)
    endif()
    if(faiss_FOUND AND TARGET matcher_engines_bench)
      target_link_libraries(matcher_engines_bench PRIVATE faiss)
      target_compile_definitions(matcher_engines_bench PRIVATE PSFM_HAVE_FAISS=1)
    endif()
  endif()
endif()
