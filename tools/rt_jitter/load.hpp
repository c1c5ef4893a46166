#pragma once
// Background load for the jitter test, in a child process of its own so that neither our
// measurement nor cyclictest's shares its address space (no mlockall over it, no TLB
// shootdowns of its munmaps in our threads): both see the same outside load.

#include <sys/types.h>

namespace rt_jitter {

class BackgroundLoad {
 public:
  /// Forks a child running cpu_hogs spinning threads and mem_hogs threads that allocate,
  /// touch and free 64 MiB blocks, at normal priority. Call before starting any thread.
  /// Throws std::system_error if fork fails. Nothing is started for 0 + 0.
  BackgroundLoad(int cpu_hogs, int mem_hogs);
  ~BackgroundLoad();  ///< stops the child
  BackgroundLoad(const BackgroundLoad&) = delete;
  BackgroundLoad& operator=(const BackgroundLoad&) = delete;

 private:
  pid_t child_ = -1;
};

}  // namespace rt_jitter
