# Install.PutsTheDeployablePartsUnderThePrefix: `cmake --install BUILD_DIR --prefix PREFIX` into
# an empty prefix, then every deployable part must be there, the installed executables must
# answer --help with status 0 and the installed kuka_sim must load the installed model.
#   cmake -DBUILD_DIR=<build> -DPREFIX=<empty dir> -DSOURCE_DIR=<source> [-DCONFIG=<cfg>]
#         -P tests/install_check.cmake
foreach(var BUILD_DIR PREFIX SOURCE_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "install_check: -D${var}=... is required")
  endif()
endforeach()

file(REMOVE_RECURSE "${PREFIX}")
set(config_args)
if(CONFIG)
  set(config_args --config "${CONFIG}")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${PREFIX}"
                        ${config_args}
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${status}):\n${out}${err}")
endif()

# What a customer deploys (README, "Deploying on the real cell").
set(expected bin/firmware bin/kuka_sim bin/demo bin/rt_jitter bin/sysid
             share/softmpc/scripts/score_run.py share/softmpc/scripts/grid.py
             share/softmpc/model/iiwa14_kuka_sim.xml)
file(GLOB config_headers RELATIVE "${SOURCE_DIR}/config" "${SOURCE_DIR}/config/*.hpp")
if(NOT config_headers)
  message(FATAL_ERROR "install_check: no config/*.hpp under ${SOURCE_DIR}")
endif()
foreach(header ${config_headers})
  list(APPEND expected include/softmpc/config/${header})
endforeach()
set(missing)
foreach(file ${expected})
  if(NOT EXISTS "${PREFIX}/${file}")
    list(APPEND missing ${file})
  endif()
endforeach()
# And everything the install says it wrote (the manifest sits in the build directory).
if(EXISTS "${BUILD_DIR}/install_manifest.txt")
  file(STRINGS "${BUILD_DIR}/install_manifest.txt" manifest)
  foreach(file ${manifest})
    if(NOT EXISTS "${file}")
      list(APPEND missing ${file})
    endif()
  endforeach()
endif()
if(missing)
  message(FATAL_ERROR "not installed under ${PREFIX}: ${missing}\n${out}")
endif()
function(expect_success)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err
                  TIMEOUT 5)
  if(NOT status EQUAL 0)
    string(REPLACE ";" " " command "${ARGN}")
    message(FATAL_ERROR "`${command}` exited with ${status}:\n${out}${err}")
  endif()
endfunction()
foreach(program firmware kuka_sim demo rt_jitter sysid)
  expect_success("${PREFIX}/bin/${program}" --help)
endforeach()
# The installed model is complete on its own: 10 lockstep periods (0.2 s of wall time) with no
# client, on ephemeral ports, the monitoring messages sent to the discard port (not to 30200,
# where a test running alongside may listen).
expect_success("${PREFIX}/bin/kuka_sim" --model "${PREFIX}/share/softmpc/model/iiwa14_kuka_sim.xml"
               --robot 127.0.0.1:0 --sensor 127.0.0.1:0 --client 127.0.0.1:9 --duration 0.01
               --quiet)
