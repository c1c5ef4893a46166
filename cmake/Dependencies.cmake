# Third-party packages, all from Debian 12 (see README). Eigen is a system include so that its
# own warnings never hide ours.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# CLI11 (libcli11-dev, header only): the command lines of the firmware and the tools
# (firmware/setup). nlohmann-json (nlohmann-json3-dev, header only): the JSON they write and read
# after or before a run. Neither is used on a control or planner loop.
find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)

if(SOFTMPC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  # libprotobuf + protoc (protobuf-compiler, libprotobuf-dev): the oracle of the FRI codec
  # tests only; the firmware's codec does not use it.
  find_package(Protobuf REQUIRED)
endif()
if(SOFTMPC_BUILD_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SOFTMPC_BUILD_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
if(SOFTMPC_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  # Boost.Lockfree's spsc_queue (libboost-dev, header only): the yardstick of rt::SpscRing.
  # Boost::headers is an imported target, so its headers are system includes.
  find_package(Boost REQUIRED)
endif()
if(SOFTMPC_BUILD_TESTS OR SOFTMPC_BUILD_BENCH)
  # Orocos KDL: an independent reference for the rigid-body dynamics (tests and bench only).
  find_package(orocos_kdl REQUIRED)
  add_library(softmpc_kdl INTERFACE)
  target_include_directories(softmpc_kdl SYSTEM INTERFACE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(softmpc_kdl INTERFACE ${orocos_kdl_LIBRARIES})
  # Ipopt (Debian's coinor-libipopt-dev, 3.11.9 with MUMPS): the direct-collocation baseline of
  # the solver comparison (tools/baselines). An imported target, so its headers are system
  # includes and its own warnings never hide ours.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
  add_library(softmpc_ipopt INTERFACE)
  target_link_libraries(softmpc_ipopt INTERFACE PkgConfig::IPOPT)
  # MuJoCo 2.2.2 (libmujoco-dev; its config names libqhull-dev's include folder): the plant of
  # the KUKA simulator (tools/kuka_sim). Imported target mujoco::mujoco, so system includes.
  find_package(mujoco REQUIRED)
endif()
