cmake_minimum_required(VERSION 3.25)
project(sedpack VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Build settings
# ---------------------------------------------------------------------------
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SEDPACK_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(SEDPACK_NATIVE "Optimise for the build machine (-march=native)" OFF)
option(SEDPACK_BUILD_TESTS "Build the test suite" ON)
option(SEDPACK_BUILD_BENCH "Build the benchmarks" ON)
option(SEDPACK_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; fuzz/README.md)" OFF)
option(SEDPACK_BUILD_PYTHON "Build the Python module (pybind11, Debian's /usr/bin/python3)" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
# Results must not depend on how the compiler contracts a*b+c: keep IEEE semantics.
add_compile_options(-ffp-contract=off -fno-math-errno)
if(SEDPACK_NATIVE)
  add_compile_options(-march=native)
endif()
if(SEDPACK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  # No forced inlining under the sanitizers (src/sedpack/geometry/forced_inline.hpp says why).
  add_compile_definitions(SEDPACK_NO_FORCED_INLINE)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---------------------------------------------------------------------------
# Dependencies (Debian packages; scripts/install-deps.sh installs them)
# ---------------------------------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
# zlib (a dependency of libpng already): its crc32 checksums the checkpoints.
find_package(ZLIB REQUIRED)

# ---------------------------------------------------------------------------
# The engine library: every .cpp under src/sedpack
# ---------------------------------------------------------------------------
file(GLOB_RECURSE SEDPACK_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/sedpack/*.cpp)
add_library(sedpack_core STATIC ${SEDPACK_SOURCES})
target_include_directories(sedpack_core PUBLIC ${PROJECT_SOURCE_DIR}/src)

# sedpack::build_info() (src/sedpack/io/build_info.hpp): the commit, compiler and flags of this
# build, in every summary.json and in `sedpack --version`. Its source is rewritten at every build
# by cmake/build_info.cmake, and only when the commit or the settings change.
string(TOUPPER "${CMAKE_BUILD_TYPE}" SEDPACK_BUILD_TYPE_UPPER)
set(SEDPACK_INFO_FLAGS "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${SEDPACK_BUILD_TYPE_UPPER}}")
if(SEDPACK_NATIVE)
  string(APPEND SEDPACK_INFO_FLAGS " -march=native")
endif()
if(SEDPACK_SANITIZE)
  string(APPEND SEDPACK_INFO_FLAGS " -fsanitize=address,undefined")
endif()
set(SEDPACK_BUILD_INFO_CPP ${PROJECT_BINARY_DIR}/generated/build_info.cpp)
set(SEDPACK_BUILD_INFO_ARGS -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${SEDPACK_BUILD_INFO_CPP}
  -DVERSION=${PROJECT_VERSION}
  "-DCOMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  -DBUILD_TYPE=${CMAKE_BUILD_TYPE} "-DFLAGS=${SEDPACK_INFO_FLAGS}")
execute_process(COMMAND ${CMAKE_COMMAND} ${SEDPACK_BUILD_INFO_ARGS}
  -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake)
add_custom_target(sedpack_build_info_source
  COMMAND ${CMAKE_COMMAND} ${SEDPACK_BUILD_INFO_ARGS}
    -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${SEDPACK_BUILD_INFO_CPP}
  COMMENT "Build identity (cmake/build_info.cmake)" VERBATIM)
add_library(sedpack_build_info STATIC ${SEDPACK_BUILD_INFO_CPP})
add_dependencies(sedpack_build_info sedpack_build_info_source)
target_include_directories(sedpack_build_info PUBLIC ${PROJECT_SOURCE_DIR}/src)

target_link_libraries(sedpack_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX fmt::fmt
  nlohmann_json::nlohmann_json PkgConfig::TOMLPP PNG::PNG ZLIB::ZLIB sedpack_build_info)
target_compile_definitions(sedpack_core PUBLIC EIGEN_NO_DEBUG)
if(SEDPACK_BUILD_PYTHON)
  # The Python module links the library into a shared object. -fno-semantic-interposition keeps
  # the inlining of a non-PIC build (no function of the library is replaced at load time).
  set_target_properties(sedpack_core sedpack_build_info PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(sedpack_core PRIVATE -fno-semantic-interposition)
endif()

add_executable(sedpack apps/sedpack_main.cpp)
target_link_libraries(sedpack PRIVATE sedpack_core CLI11::CLI11)
# The last place find_script (src/sedpack/io/scripts.cpp) looks for scripts/plot_*.py: the source
# tree, for a build folder outside it (cmake -B /elsewhere).
set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/sedpack/io/scripts.cpp APPEND PROPERTY
  COMPILE_DEFINITIONS SEDPACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(sedpack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# cmake --install BUILD [--prefix PREFIX]: PREFIX/bin/sedpack and the plot scripts it runs in
# PREFIX/share/sedpack (where find_script looks beside an installed binary).
include(GNUInstallDirs)
install(TARGETS sedpack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS scripts/plot_run.py scripts/plot_sweep.py
  DESTINATION ${CMAKE_INSTALL_DATADIR}/sedpack)

if(SEDPACK_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(SEDPACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SEDPACK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SEDPACK_FUZZ)
  enable_testing()  # the fuzz targets' ctest label `fuzz`, also without SEDPACK_BUILD_TESTS
  add_subdirectory(fuzz)
endif()
