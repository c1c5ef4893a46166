# Per-target build settings: warnings, sanitizers and tuning, applied with softmpc_target().

function(softmpc_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Woverloaded-virtual
                                           -Wnull-dereference -Wdouble-promotion -Wformat=2)
  if(SOFTMPC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

function(softmpc_sanitizers target)
  if(SOFTMPC_SANITIZE)
    list(JOIN SOFTMPC_SANITIZE "," san)
    target_compile_options(${target} PRIVATE -fsanitize=${san} -fno-omit-frame-pointer
                                             -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${san})
    # GCC 12's -Wmaybe-uninitialized is unreliable under the sanitizers' instrumentation at -O1
    # (false reports inside Eigen's alias check and std::function); release keeps the warning.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
    endif()
  endif()
endfunction()

function(softmpc_tuning target)
  if(SOFTMPC_ARCH)
    target_compile_options(${target} PRIVATE -march=${SOFTMPC_ARCH})
  endif()
endfunction()

# Everything the project builds goes through here.
function(softmpc_target target)
  softmpc_warnings(${target})
  softmpc_sanitizers(${target})
  softmpc_tuning(${target})
endfunction()
