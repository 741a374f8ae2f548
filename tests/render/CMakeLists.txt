# Tests of mpscave_render: surface reconstruction, mesh files, the off-screen renderer (golden images).
add_executable(mpscave_render_tests SurfaceTest.cpp MeshIoTest.cpp RendererTest.cpp)
target_link_libraries(mpscave_render_tests PRIVATE mpscave_render mpscave_warnings GTest::gtest_main TBB::tbb)
target_compile_definitions(mpscave_render_tests PRIVATE MPSCAVE_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
gtest_discover_tests(mpscave_render_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
