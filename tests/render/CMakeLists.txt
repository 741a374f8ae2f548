# Tests of mpscave_render: surface reconstruction, mesh files, the off-screen renderer (golden images).
add_executable(mpscave_render_tests SurfaceTest.cpp MeshIoTest.cpp RendererTest.cpp)
target_link_libraries(mpscave_render_tests PRIVATE mpscave_render mpscave_warnings GTest::gtest_main TBB::tbb)
target_compile_definitions(mpscave_render_tests PRIVATE MPSCAVE_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
gtest_discover_tests(mpscave_render_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${MPSCAVE_TEST_TIMEOUT})

# Desktop windows need an X display: run under Xvfb (xvfb-run, Debian package xvfb).
find_program(XVFB_RUN xvfb-run REQUIRED)
add_executable(mpscave_window_tests WindowTest.cpp)
target_link_libraries(mpscave_window_tests PRIVATE mpscave_render mpscave_warnings GTest::gtest_main)
add_test(NAME Window COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x1024x24" $<TARGET_FILE:mpscave_window_tests>)
set_tests_properties(Window PROPERTIES TIMEOUT 120)
