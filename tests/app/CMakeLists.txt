# Tests of the mpscave binary: exit codes, messages, output files.
add_executable(mpscave_app_tests SimulateCommandTest.cpp)
target_link_libraries(mpscave_app_tests PRIVATE mpscave_warnings GTest::gtest_main)
target_compile_definitions(mpscave_app_tests PRIVATE MPSCAVE_BINARY="$<TARGET_FILE:mpscave>"
                                                     MPSCAVE_ASSETS="${MPSCAVE_ASSETS}")
add_dependencies(mpscave_app_tests mpscave)
gtest_discover_tests(mpscave_app_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
