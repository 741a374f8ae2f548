# Benchmark programs: they print figures, they assert nothing (see README "Measuring").
add_executable(mpscave_bench_sim sim_bench.cpp)
target_link_libraries(mpscave_bench_sim PRIVATE mpscave_sim mpscave_warnings TBB::tbb CLI11::CLI11)
target_compile_definitions(mpscave_bench_sim PRIVATE MPSCAVE_ASSETS="${PROJECT_SOURCE_DIR}/assets")

add_executable(mpscave_bench_surface surface_bench.cpp)
target_link_libraries(mpscave_bench_surface PRIVATE mpscave_render mpscave_warnings TBB::tbb CLI11::CLI11)

add_executable(mpscave_bench_render render_bench.cpp)
target_link_libraries(mpscave_bench_render PRIVATE mpscave_render mpscave_warnings CLI11::CLI11)

# The accuracy/stability study behind docs/accuracy.md (scripts/study runs it and draws the charts).
get_filename_component(MPSCAVE_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
add_executable(mpscave_study study.cpp)
target_link_libraries(mpscave_study PRIVATE mpscave_sim mpscave_warnings TBB::tbb CLI11::CLI11)
target_compile_definitions(mpscave_study PRIVATE MPSCAVE_ASSETS="${PROJECT_SOURCE_DIR}/assets"
                                                 MPSCAVE_SHARED_DATA="${MPSCAVE_SHARED_DATA_DIR}")

# Which shipped scenes run live (simulated seconds per wall second, with a surface per frame).
add_executable(mpscave_bench_scenes scenes_bench.cpp ${PROJECT_SOURCE_DIR}/app/SurfaceCommand.cpp ${PROJECT_SOURCE_DIR}/app/SceneGeometry.cpp)
target_include_directories(mpscave_bench_scenes PRIVATE ${PROJECT_SOURCE_DIR}/app)
target_link_libraries(mpscave_bench_scenes PRIVATE mpscave_render mpscave_sim mpscave_warnings TBB::tbb CLI11::CLI11)
target_compile_definitions(mpscave_bench_scenes PRIVATE MPSCAVE_ASSETS="${PROJECT_SOURCE_DIR}/assets")
