find_package(GTest REQUIRED)
include(GoogleTest)
# Reference data (../shared/data beside the checkout, or where MPSCAVE_SHARED_DATA points) and the
# project's own assets, for the tests.
get_filename_component(mpscave_default_shared_data "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(MPSCAVE_SHARED_DATA "${mpscave_default_shared_data}"
    CACHE PATH "Folder of the measured reference data the validation tests compare with")
if(NOT EXISTS "${MPSCAVE_SHARED_DATA}/martin_moyce_1952.csv")
  message(WARNING "No reference data at ${MPSCAVE_SHARED_DATA} (martin_moyce_1952.csv): the dam-break "
                  "validation tests will fail. Clone beside ../shared or configure with "
                  "-DMPSCAVE_SHARED_DATA=/path/to/shared/data.")
endif()
set(MPSCAVE_ASSETS "${PROJECT_SOURCE_DIR}/assets")
# Each test's limit: seconds in a release build; ThreadSanitizer runs them 5-15 times slower.
set(MPSCAVE_TEST_TIMEOUT 300)
if(MPSCAVE_TSAN)
  set(MPSCAVE_TEST_TIMEOUT 1800)
endif()
add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(vr)
add_subdirectory(app)
if(MPSCAVE_TSAN)
  add_subdirectory(tsan)
endif()
