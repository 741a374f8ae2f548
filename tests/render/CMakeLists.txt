# Tests of mpscave_render: surface reconstruction and mesh files.
add_executable(mpscave_render_tests SurfaceTest.cpp MeshIoTest.cpp)
target_link_libraries(mpscave_render_tests PRIVATE mpscave_render mpscave_warnings GTest::gtest_main TBB::tbb)
gtest_discover_tests(mpscave_render_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
