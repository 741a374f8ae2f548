# Tests of the mpscave binary: exit codes, messages, output files.
add_executable(mpscave_app_tests SimulateCommandTest.cpp)
target_include_directories(mpscave_app_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
target_link_libraries(mpscave_app_tests PRIVATE mpscave_sim mpscave_warnings GTest::gtest_main)  # sim: test snapshots
target_compile_definitions(mpscave_app_tests PRIVATE MPSCAVE_BINARY="$<TARGET_FILE:mpscave>"
                                                     MPSCAVE_ASSETS="${MPSCAVE_ASSETS}")
add_dependencies(mpscave_app_tests mpscave)
if(TARGET mpscave_study)  # the study's resume test (bench/ built)
  target_compile_definitions(mpscave_app_tests PRIVATE MPSCAVE_STUDY="$<TARGET_FILE:mpscave_study>")
  add_dependencies(mpscave_app_tests mpscave_study)
endif()
gtest_discover_tests(mpscave_app_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${MPSCAVE_TEST_TIMEOUT})

# Scene meshes as solids (app/SceneGeometry.cpp with the sim and render layers) and the CAVE golden image.
add_executable(mpscave_scene_tests SceneGeometryTest.cpp ${PROJECT_SOURCE_DIR}/app/SceneGeometry.cpp)
target_include_directories(mpscave_scene_tests PRIVATE ${PROJECT_SOURCE_DIR}/app ${PROJECT_SOURCE_DIR}/tests/common)
target_link_libraries(mpscave_scene_tests PRIVATE mpscave_sim mpscave_render mpscave_warnings GTest::gtest_main TBB::tbb)
target_compile_definitions(mpscave_scene_tests PRIVATE MPSCAVE_BINARY="$<TARGET_FILE:mpscave>"
                                                       MPSCAVE_ASSETS="${MPSCAVE_ASSETS}"
                                                       MPSCAVE_APP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
add_dependencies(mpscave_scene_tests mpscave)
gtest_discover_tests(mpscave_scene_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${MPSCAVE_TEST_TIMEOUT})
