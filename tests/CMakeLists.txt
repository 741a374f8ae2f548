find_package(GTest REQUIRED)
include(GoogleTest)
# Reference data (../shared/data beside the checkout) and the project's own assets, for the tests.
get_filename_component(MPSCAVE_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(MPSCAVE_ASSETS "${PROJECT_SOURCE_DIR}/assets")
add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(vr)
add_subdirectory(app)
