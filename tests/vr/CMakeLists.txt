# Tests of mpscave_vr: projections, display files, stereo output, tracking, and seams on rendered walls.
add_executable(mpscave_vr_tests ProjectionTest.cpp DisplayTest.cpp OffscreenTest.cpp TrackingTest.cpp
                                DTrackTest.cpp CaveRenderTest.cpp)
target_link_libraries(mpscave_vr_tests PRIVATE mpscave_vr mpscave_warnings GTest::gtest_main)
target_compile_definitions(mpscave_vr_tests PRIVATE MPSCAVE_ASSETS="${MPSCAVE_ASSETS}"
                                                    MPSCAVE_VR_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(mpscave_vr_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
