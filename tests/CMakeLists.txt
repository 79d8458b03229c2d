find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per folder; every .cpp in the folder belongs to it.
#   unit        fast, exact or brute-force checks              (default run)
#   physics     short simulations against analytic results     (default run)
#   regression  whole-program checks (CLI, outputs, resume)    (default run)
#   long        longer physics runs: `ctest -L long`           (NOT in the default run)
#   cluster     a real single-node Slurm drives the shipped job-array script (tests/cluster;
#               `ctest -L cluster`, run by scripts/test.sh after the default run; docs/CLUSTER.md)
#   python      pytest of scripts/ and of the Python module            (default run)
#   docs        committed study tables against their summaries          (default run)
function(sedpack_test_folder folder label)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(test_${folder} ${srcs})
  target_link_libraries(test_${folder} PRIVATE sedpack_core GTest::gtest GTest::gtest_main)
  target_include_directories(test_${folder} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(test_${folder} PRIVATE
    SEDPACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SEDPACK_BINARY="$<TARGET_FILE:sedpack>")
  add_dependencies(test_${folder} sedpack)
  # Tests whose suite or test name starts with Long (LongSedimentation.*, *.LongRichardson...) are
  # labelled `long` and left out of the default run; a name with Long inside it is not.
  # Idle OpenMP threads sleep instead of spinning: ctest runs two tests at once on a 2-core
  # machine, and spinning threads of one starve the other (results do not depend on it).
  gtest_discover_tests(test_${folder}
    TEST_FILTER "-Long*:*.Long*"
    PROPERTIES LABELS ${label} ENVIRONMENT OMP_WAIT_POLICY=passive
    DISCOVERY_TIMEOUT 60)
  gtest_discover_tests(test_${folder}
    TEST_FILTER "Long*:*.Long*"
    TEST_PREFIX "long."
    PROPERTIES LABELS long ENVIRONMENT OMP_WAIT_POLICY=passive
    DISCOVERY_TIMEOUT 60)
endfunction()

sedpack_test_folder(unit unit)
sedpack_test_folder(physics physics)
sedpack_test_folder(regression regression)

# The cluster test: starts munged, slurmctld and slurmd under a temporary folder (root only);
# exit 77 (skipped, with the reason on its output) where it cannot.
add_test(NAME cluster.slurm_sweep
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/slurm_sweep_test.sh $<TARGET_FILE:sedpack>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(cluster.slurm_sweep PROPERTIES LABELS cluster SKIP_RETURN_CODE 77
  TIMEOUT 2400 ENVIRONMENT OMP_WAIT_POLICY=passive)

# The study scripts of scripts/ (tests/python/test_scripts.py): Debian's /usr/bin/python3 with
# pytest, no module needed.
if(EXISTS /usr/bin/python3)
  add_test(NAME python.scripts
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/python/test_scripts.py)
  set_tests_properties(python.scripts PROPERTIES LABELS python TIMEOUT 120)
  # The Phi_SLP study's committed tables (docs/figures/slp/ and the table in docs/REPRODUCTION.md)
  # are those that `sweep --collect` makes from its committed per-case summaries: fails when a
  # summary is committed without remaking the tables, or a table is edited by hand.
  add_test(NAME docs.slp_tables_match_the_committed_summaries
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slp_tables.sh --check)
  set_tests_properties(docs.slp_tables_match_the_committed_summaries PROPERTIES LABELS docs
    TIMEOUT 120 ENVIRONMENT "SEDPACK=$<TARGET_FILE:sedpack>;MPLBACKEND=Agg")
endif()

# The Python module (python/, docs/PYTHON.md) against the binary it wraps: pytest with Debian's
# /usr/bin/python3, the module from the build tree.
get_property(SEDPACK_PYTHON_EXECUTABLE GLOBAL PROPERTY SEDPACK_PYTHON_EXECUTABLE)
if(TARGET _sedpack AND SEDPACK_PYTHON_EXECUTABLE)
  add_test(NAME python.module
    COMMAND ${SEDPACK_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/python/test_module.py)
  set_tests_properties(python.module PROPERTIES LABELS python TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SEDPACK_BINARY=$<TARGET_FILE:sedpack>;OMP_WAIT_POLICY=passive;MPLBACKEND=Agg")
endif()
