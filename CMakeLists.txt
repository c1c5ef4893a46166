cmake_minimum_required(VERSION 3.25)
project(softmpc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SOFTMPC_WERROR "Treat warnings in project code as errors" OFF)
# x86-64-v3 = AVX2 + FMA (any x86 PC since about 2015). AVX-512 (native on this machine) is
# avoided: GCC 12 reports false maybe-uninitialized warnings in its intrinsics with Eigen.
set(SOFTMPC_ARCH "x86-64-v3" CACHE STRING "-march for project code ('' = compiler default)")
set(SOFTMPC_SANITIZE "" CACHE STRING "Sanitizers for project targets: '', 'address;undefined' or 'thread'")
option(SOFTMPC_BUILD_TESTS "Build the unit tests" ON)
option(SOFTMPC_BUILD_BENCH "Build the Google Benchmark executable 'bench'" ON)
option(SOFTMPC_BUILD_FUZZ "Build the libFuzzer targets of tools/fuzz (clang only)" OFF)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(ProjectOptions)
include(Dependencies)
# Install layout (`cmake --install <build> --prefix P`): bin/, share/softmpc/, include/softmpc/.
include(GNUInstallDirs)

# One target per room of the house plan; links only point one way (ARCHITECTURE.md).
add_subdirectory(config)
add_subdirectory(planner)
add_subdirectory(rt)
add_subdirectory(firmware)
add_subdirectory(tools)

# The configuration headers, for the customer to edit and rebuild with (include/softmpc/config;
# they include each other as "config/...", so -I P/include/softmpc).
file(GLOB softmpc_config_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/*.hpp)
install(FILES ${softmpc_config_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/softmpc/config)

if(SOFTMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Style gates (STYLE.md): `cmake --build --preset release --target check-format|check-tidy`.
add_custom_target(check-format COMMAND ${PROJECT_SOURCE_DIR}/tools/scripts/check_format.sh
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} USES_TERMINAL)
add_custom_target(check-tidy COMMAND ${PROJECT_SOURCE_DIR}/tools/scripts/check_tidy.sh
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} USES_TERMINAL)
add_custom_target(check-layering COMMAND ${PROJECT_SOURCE_DIR}/tools/scripts/check_layering.sh
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} USES_TERMINAL)
