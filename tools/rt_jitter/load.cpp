#include "tools/rt_jitter/load.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <system_error>
#include <thread>
#include <vector>

namespace rt_jitter {
namespace {

constexpr std::size_t kMemBlock = 64u << 20;  // [B] per allocation of a memory hog

[[noreturn]] void spin() {
  volatile std::uint64_t x = 1;
  for (;;) x = x * 6364136223846793005u + 1442695040888963407u;
}

[[noreturn]] void churnMemory() {
  for (;;) {
    // malloc of this size is an mmap, its free a munmap: page faults and TLB flushes each round.
    auto* p = static_cast<char*>(std::malloc(kMemBlock));
    if (p == nullptr) continue;
    std::memset(p, 0x5a, kMemBlock);
    std::free(p);
  }
}

}  // namespace

BackgroundLoad::BackgroundLoad(int cpu_hogs, int mem_hogs) {
  if (cpu_hogs <= 0 && mem_hogs <= 0) return;
  child_ = fork();
  if (child_ < 0) throw std::system_error(errno, std::generic_category(), "fork (load)");
  if (child_ > 0) return;
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the tool
  std::vector<std::thread> hogs;
  hogs.reserve(static_cast<std::size_t>(cpu_hogs) + static_cast<std::size_t>(mem_hogs));
  for (int i = 0; i < cpu_hogs; ++i) hogs.emplace_back(spin);
  for (int i = 0; i < mem_hogs; ++i) hogs.emplace_back(churnMemory);
  for (;;) pause();
}

BackgroundLoad::~BackgroundLoad() {
  if (child_ <= 0) return;
  kill(child_, SIGKILL);
  int status = 0;
  waitpid(child_, &status, 0);
}

}  // namespace rt_jitter
