# Every external dependency is found here, once. All come from Debian packages that
# tools/install-deps.sh installs.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d objdetect videoio)
find_package(TBB REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
# cpp-httplib (libcpp-httplib-dev) for the --http live view; Debian ships it as a library.
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
if(HMC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(HMC_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  pkg_check_modules(OROCOS_BFL IMPORTED_TARGET orocos-bfl)
endif()

# The shared data folder (real motion capture for the synthetic sequences), read in place and
# never copied into the repository. First of: $HMC_DATA_DIR; ../shared/data beside this
# checkout; ../shared/data beside the checkout this one was cloned from (a CI clone of a
# workspace checkout); the development workspace's /work/shared/data. Tests and tools take
# HMC_DATA_DIR from the environment first, then this default.
if(NOT DEFINED HMC_DATA_DIR)
  set(_hmc_data_candidates "$ENV{HMC_DATA_DIR}" "${CMAKE_SOURCE_DIR}/../shared/data")
  find_package(Git QUIET)
  if(GIT_FOUND)
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${CMAKE_SOURCE_DIR} config --get remote.origin.url
                    OUTPUT_VARIABLE _hmc_origin OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(_hmc_origin AND IS_DIRECTORY "${_hmc_origin}")
      list(APPEND _hmc_data_candidates "${_hmc_origin}/../shared/data")
    endif()
  endif()
  list(APPEND _hmc_data_candidates "/work/shared/data")
  set(_hmc_data "")
  foreach(candidate ${_hmc_data_candidates})
    if(candidate AND IS_DIRECTORY "${candidate}/motions")
      get_filename_component(_hmc_data "${candidate}" REALPATH)
      break()
    endif()
  endforeach()
  set(HMC_DATA_DIR "${_hmc_data}" CACHE PATH "Shared data folder (motions/); see README")
endif()
if(HMC_DATA_DIR)
  message(STATUS "hmc: shared data in ${HMC_DATA_DIR}")
else()
  message(WARNING "hmc: no shared data folder found (set HMC_DATA_DIR); the tests that read "
                  "real motion capture will fail, and hmc-synth --standard will not run")
endif()
