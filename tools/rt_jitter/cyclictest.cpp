#include "tools/rt_jitter/cyclictest.hpp"

#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <memory>
#include <regex>
#include <sstream>
#include <utility>

namespace rt_jitter {
namespace {

std::vector<double> numbersAfterColon(const std::string& line) {
  std::vector<double> out;
  std::istringstream s(line.substr(line.find(':') + 1));
  for (double v; s >> v;) out.push_back(v);
  return out;
}

bool startsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

}  // namespace

CyclictestResult runCyclictest(const CyclictestRun& run) {
  CyclictestResult result;
  char json_path[] = "/tmp/rt_jitter_cyclictest_XXXXXX";
  const int fd = mkstemp(json_path);
  if (fd < 0) {
    result.error = "mkstemp failed";
    return result;
  }
  close(fd);

  // -d 0: every thread at the same period (cyclictest adds 500 us per thread by default);
  // -h: all threads at the same priority, and the histogram we read back.
  std::ostringstream cmd;
  cmd << "cyclictest -q -p " << run.priority
      << " --policy=" << (run.priority > 0 ? "fifo" : "other") << " -i " << run.period_us << " -t "
      << run.threads << " -d 0 -l " << run.loops << " -h " << config::jitter::kHistogramBins
      << (run.mlock ? " -m" : "");
  if (!run.cpus.empty()) cmd << " -a " << run.cpus;
  cmd << " --json=" << json_path;
  result.command = cmd.str();

  std::string out;
  if (FILE* pipe = popen((result.command + " 2>&1").c_str(), "r")) {
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof(buf), pipe)) > 0;) out.append(buf, n);
    const int status = pclose(pipe);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      result.error = WIFEXITED(status) && WEXITSTATUS(status) == 127
                         ? "cyclictest not found (apt-get install rt-tests)"
                         : "cyclictest failed: " + out.substr(0, 500);
      unlink(json_path);
      return result;
    }
  } else {
    result.error = "popen failed";
    unlink(json_path);
    return result;
  }

  // Text part: "<bin us> <count thread 0> <count thread 1> ..." and "# Min Latencies: ..." etc.
  auto hist = std::make_unique<Histogram>(static_cast<std::int64_t>(run.period_us) * 1000);
  std::vector<double> mins, avgs, maxs, overflows;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0]))) {
      std::istringstream s(line);
      long bin = 0;
      s >> bin;
      std::uint64_t total = 0;
      for (std::uint64_t c; s >> c;) total += c;
      hist->record(bin * 1000, total);
    } else if (startsWith(line, "# Min Latencies:")) {
      mins = numbersAfterColon(line);
    } else if (startsWith(line, "# Avg Latencies:")) {
      avgs = numbersAfterColon(line);
    } else if (startsWith(line, "# Max Latencies:")) {
      maxs = numbersAfterColon(line);
    } else if (startsWith(line, "# Histogram Overflows:")) {
      overflows = numbersAfterColon(line);
    }
  }
  const auto n = static_cast<std::size_t>(run.threads);
  if (mins.size() != n || maxs.size() != n || overflows.size() != n) {
    result.error = "cannot parse cyclictest's histogram output: " + out.substr(0, 500);
    unlink(json_path);
    return result;
  }
  // Overflowed samples are only known to lie below the thread's max: recorded at it (an upper
  // bound, as our histogram does).
  for (std::size_t i = 0; i < n; ++i) {
    hist->record(static_cast<std::int64_t>(maxs[i]) * 1000,
                 static_cast<std::uint64_t>(overflows[i]));
  }

  // JSON part: the exact per-thread averages (the text rounds them to 1 us).
  std::string json;
  if (FILE* f = std::fopen(json_path, "r")) {
    char buf[4096];
    for (std::size_t got; (got = std::fread(buf, 1, sizeof(buf), f)) > 0;) json.append(buf, got);
    std::fclose(f);
  }
  unlink(json_path);
  const std::regex thread_re(
      R"re("cycles":\s*(\d+),\s*"min":\s*(\d+),\s*"max":\s*(\d+),\s*"avg":\s*([0-9.]+))re");
  for (auto it = std::sregex_iterator(json.begin(), json.end(), thread_re);
       it != std::sregex_iterator(); ++it) {
    result.threads.push_back(
        {std::stol((*it)[1]), std::stod((*it)[2]), std::stod((*it)[4]), std::stod((*it)[3])});
  }
  if (result.threads.size() != n) {  // older cyclictest without --json: the text's averages
    result.threads.clear();
    for (std::size_t i = 0; i < n; ++i) {
      result.threads.push_back({run.loops, mins[i], i < avgs.size() ? avgs[i] : 0.0, maxs[i]});
    }
  }

  result.histogram = std::move(hist);
  return result;
}

CyclictestTotal::CyclictestTotal(std::int64_t miss_threshold_ns)
    : histogram_(std::make_unique<Histogram>(miss_threshold_ns)) {}

void CyclictestTotal::add(const CyclictestResult& run) {
  if (!run.histogram) return;
  histogram_->merge(*run.histogram);
  if (threads_.empty()) {
    threads_ = run.threads;
    return;
  }
  for (std::size_t i = 0; i < threads_.size() && i < run.threads.size(); ++i) {
    CyclictestThread& t = threads_[i];
    const CyclictestThread& r = run.threads[i];
    const auto cycles = t.cycles + r.cycles;
    t.avg_us = cycles > 0 ? (t.avg_us * static_cast<double>(t.cycles) +
                             r.avg_us * static_cast<double>(r.cycles)) /
                                static_cast<double>(cycles)
                          : 0.0;
    t.cycles = cycles;
    t.min_us = std::min(t.min_us, r.min_us);
    t.max_us = std::max(t.max_us, r.max_us);
  }
}

Summary CyclictestTotal::summary() const {
  // Percentiles and misses from the histogram; min, mean and max exact from cyclictest.
  Summary s = summarize(*histogram_);
  if (threads_.empty()) return s;
  double weighted = 0;
  long cycles = 0;
  s.min_us = threads_.front().min_us;
  s.max_us = threads_.front().max_us;
  for (const CyclictestThread& t : threads_) {
    weighted += t.avg_us * static_cast<double>(t.cycles);
    cycles += t.cycles;
    s.min_us = std::min(s.min_us, t.min_us);
    s.max_us = std::max(s.max_us, t.max_us);
  }
  s.cycles = static_cast<std::uint64_t>(cycles);
  s.avg_us = cycles > 0 ? weighted / static_cast<double>(cycles) : 0.0;
  return s;
}

}  // namespace rt_jitter
