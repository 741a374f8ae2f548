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

# scripts/plot-particles on a simulate output folder (it reads the VTU files itself) and
# scripts/plot-surface on a surface mesh. Both need Debian's python3-matplotlib, which scripts/test
# installs.
execute_process(COMMAND /usr/bin/python3 -c "import numpy, matplotlib" RESULT_VARIABLE MPSCAVE_PLOT_PYTHON
                OUTPUT_QUIET ERROR_QUIET)
if(MPSCAVE_PLOT_PYTHON EQUAL 0)
  set(plot_dir ${CMAKE_CURRENT_BINARY_DIR}/plot_particles)
  add_test(NAME Scripts.PlotParticlesDrawsASimulateOutput
           COMMAND bash -c "rm -rf '${plot_dir}' && '$<TARGET_FILE:mpscave>' simulate '${MPSCAVE_ASSETS}/scenes/hydrostatic_2d.json' --until 0.05 --out '${plot_dir}' && /usr/bin/python3 '${PROJECT_SOURCE_DIR}/scripts/plot-particles' '${plot_dir}' '${plot_dir}/frames.png' && test -s '${plot_dir}/frames.png'")
  set_tests_properties(Scripts.PlotParticlesDrawsASimulateOutput PROPERTIES TIMEOUT ${MPSCAVE_TEST_TIMEOUT})
  # scripts/plot-surface on a mesh from `mpscave surface` (the 3D dam break's column at t = 0).
  set(surface_dir ${CMAKE_CURRENT_BINARY_DIR}/plot_surface)
  add_test(NAME Scripts.PlotSurfaceDrawsAMeshOfTheSurfaceCommand
           COMMAND bash -c "rm -rf '${surface_dir}' && '$<TARGET_FILE:mpscave>' simulate '${MPSCAVE_ASSETS}/scenes/dam_break_3d.json' --until 0 --out '${surface_dir}' && '$<TARGET_FILE:mpscave>' surface '${surface_dir}/particles_00000.vtu' --out '${surface_dir}/column.ply' && '${PROJECT_SOURCE_DIR}/scripts/plot-surface' '${surface_dir}/column.ply' --out '${surface_dir}/column.png' && test -s '${surface_dir}/column.png'")
  set_tests_properties(Scripts.PlotSurfaceDrawsAMeshOfTheSurfaceCommand PROPERTIES TIMEOUT ${MPSCAVE_TEST_TIMEOUT})
else()
  message(STATUS "python3-matplotlib not found: the tests of scripts/plot-particles and plot-surface are not added (scripts/test installs it)")
endif()

# The command lines README.md and docs/*.md show: their subcommands and options exist, the files they name
# exist, and a code block's lines parse (scripts/check-doc-commands).
add_test(NAME Docs.CommandLinesParseAndNameFilesThatExist
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check-doc-commands $<TARGET_FILE:mpscave> ${PROJECT_SOURCE_DIR})
set_tests_properties(Docs.CommandLinesParseAndNameFilesThatExist PROPERTIES TIMEOUT ${MPSCAVE_TEST_TIMEOUT})
