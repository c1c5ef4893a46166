# Mutations of the real configuration headers that must fail to compile (one per kind of value).
# softmpc_config_rejects(<name> <header> <from> <to> <expected static_assert message part>)
function(softmpc_config_rejects name header from to expect)
  add_test(NAME ConfigHeader.Rejects${name}
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/config_mutations/${name}
                   -DCXX=${CMAKE_CXX_COMPILER} -DHEADER=${header} "-DFROM=${from}" "-DTO=${to}"
                   "-DEXPECT=${expect}" -P ${CMAKE_CURRENT_SOURCE_DIR}/config/compile_fail.cmake)
endfunction()

softmpc_config_rejects(UnorderedJointLimits config/robot.hpp "deg(-120), deg(120), deg(85)"
                       "deg(130), deg(120), deg(85)" "robot: masses, inertias and limits")
softmpc_config_rejects(MasslessLink config/robot.hpp "6.35, {0.0003" "0.0, {0.0003"
                       "robot: masses")
softmpc_config_rejects(ZeroTipRadius config/robot.hpp ".tip_radius = 0.015," ".tip_radius = 0.0,"
                       "tip radius positive")
softmpc_config_rejects(PoissonRatioOfOneHalf config/contact.hpp "kPoisson = 0.49;"
                       "kPoisson = 0.5;" "nu < 0.5")
softmpc_config_rejects(NonPositiveModulus config/contact.hpp "kYoungModulus = 50e3;"
                       "kYoungModulus = -50e3;" "E > 0")
softmpc_config_rejects(NonUnitNormal config/contact.hpp "kNormal{0.0, 0.0, 1.0}"
                       "kNormal{0.0, 0.0, 2.0}" "|n| = 1")
softmpc_config_rejects(ZeroTimeStep config/planner.hpp "kDt = 0.02;" "kDt = 0.0;"
                       "horizon: dt and N positive")
softmpc_config_rejects(MalformedRobotAddress config/link.hpp "192.170.10.2" "192.170.10.256"
                       "link: addresses")
softmpc_config_rejects(ZeroCountsPerForce config/link.hpp "kCountsPerForce = 1e6;"
                       "kCountsPerForce = 0.0;" "link: counts per unit")
