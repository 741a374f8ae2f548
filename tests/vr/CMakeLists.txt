# Tests of mpscave_vr: projections, display files, stereo output, tracking, and seams on rendered walls.
add_executable(mpscave_vr_tests ProjectionTest.cpp DisplayTest.cpp OffscreenTest.cpp TrackingTest.cpp
                                DTrackTest.cpp CaveRenderTest.cpp)
target_link_libraries(mpscave_vr_tests PRIVATE mpscave_vr mpscave_warnings GTest::gtest_main)
target_compile_definitions(mpscave_vr_tests PRIVATE MPSCAVE_ASSETS="${MPSCAVE_ASSETS}"
                                                    MPSCAVE_VR_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(mpscave_vr_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${MPSCAVE_TEST_TIMEOUT})

# OpenXR: a test runtime (a shared library the Khronos loader negotiates with, chosen by XR_RUNTIME_JSON)
# and the tests that run `mpscave run --display openxr.json` against it.
find_package(OpenXR REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
add_library(mpscave_test_xr_runtime SHARED openxr/TestRuntime.cpp)
target_link_libraries(mpscave_test_xr_runtime PRIVATE OpenXR::headers PkgConfig::EPOXY)
set_target_properties(mpscave_test_xr_runtime PROPERTIES CXX_VISIBILITY_PRESET hidden)
target_compile_options(mpscave_test_xr_runtime PRIVATE -Wall -Wextra -Wno-missing-field-initializers)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/mpscave_test_xr_runtime.json CONTENT
"{\"file_format_version\": \"1.0.0\", \"runtime\": {\"name\": \"mpscave test runtime\", \"library_path\": \"$<TARGET_FILE:mpscave_test_xr_runtime>\"}}\n")
add_executable(mpscave_openxr_tests OpenXrTest.cpp)
target_include_directories(mpscave_openxr_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
target_link_libraries(mpscave_openxr_tests PRIVATE mpscave_render mpscave_warnings GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(mpscave_openxr_tests PRIVATE MPSCAVE_BINARY="$<TARGET_FILE:mpscave>"
                                                        MPSCAVE_ASSETS="${MPSCAVE_ASSETS}"
                                                        MPSCAVE_VR_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                                        MPSCAVE_TEST_XR_RUNTIME="${CMAKE_CURRENT_BINARY_DIR}/mpscave_test_xr_runtime.json")
add_dependencies(mpscave_openxr_tests mpscave mpscave_test_xr_runtime)
gtest_discover_tests(mpscave_openxr_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${MPSCAVE_TEST_TIMEOUT})
