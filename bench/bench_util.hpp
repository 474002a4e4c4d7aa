#pragma once
// Small timing helpers shared by the benchmarks: run a body many times, report median and p95.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <string>
#include <vector>

namespace freecover::bench {

struct Stats {
  double median = 0, p95 = 0, min = 0;  // seconds
};

inline Stats summarize(std::vector<double> samples) {
  std::sort(samples.begin(), samples.end());
  Stats s;
  if (samples.empty()) return s;
  s.min = samples.front();
  s.median = samples[samples.size() / 2];
  s.p95 = samples[std::min(samples.size() - 1, samples.size() * 95 / 100)];
  return s;
}

/// Times `body` in `repeats` batches of `batch` calls; returns per-call statistics in seconds.
template <class F>
Stats time_per_call(F&& body, int repeats = 31, int batch = 1000) {
  std::vector<double> samples;
  samples.reserve(repeats);
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < batch; ++i) body(i);
    const auto t1 = std::chrono::steady_clock::now();
    samples.push_back(std::chrono::duration<double>(t1 - t0).count() / batch);
  }
  return summarize(samples);
}

/// This thread's CPU time, s: on a shared, loaded machine the wall clock also counts the time other
/// processes hold the core.
inline double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Like time_per_call, in this thread's CPU time.
template <class F>
Stats cpu_time_per_call(F&& body, int repeats = 31, int batch = 1000) {
  std::vector<double> samples;
  samples.reserve(repeats);
  for (int r = 0; r < repeats; ++r) {
    const double t0 = thread_cpu_seconds();
    for (int i = 0; i < batch; ++i) body(i);
    samples.push_back((thread_cpu_seconds() - t0) / batch);
  }
  return summarize(samples);
}

}  // namespace freecover::bench
