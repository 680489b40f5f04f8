// A bounded worker pool for independent tasks: the one place the core starts threads.
#pragma once
#include <cstddef>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "turnstyle/base/status.h"

namespace turnstyle {

/// Worker count for a request: `threads`, or the hardware concurrency when 0, at most `tasks`
/// and at least 1.
unsigned worker_count(unsigned threads, std::size_t tasks);

/// Threads kept across many rounds of small tasks (the steps of a loop), so that a round
/// costs a wake-up instead of thread starts. run() is the same contract as parallel_for; a
/// pool serves one caller at a time (run is not reentrant or thread-safe).
class WorkerPool {
 public:
  /// worker_count(threads, ∞) workers in all, the caller of run() included. When the system
  /// refuses a thread, the pool works with the ones it has (at least the caller).
  explicit WorkerPool(unsigned threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Workers in all, the caller included.
  unsigned size() const { return static_cast<unsigned>(helpers_.size()) + 1; }

  /// Runs body(i) for i in [0, count), tasks handed out in order. Returns the error of the
  /// lowest failing index (with the index as context), or OK; a thrown exception becomes
  /// kInternal. All tasks run even when one fails, so the result does not depend on
  /// scheduling.
  Status run(std::size_t count, const std::function<Status(std::size_t)>& body);

 private:
  struct Round;
  std::unique_ptr<Round> round_;
  std::vector<std::thread> helpers_;
};

/// One round of a pool of worker_count(threads, count) workers (the caller's included).
Status parallel_for(std::size_t count, unsigned threads, const std::function<Status(std::size_t)>& body);

}  // namespace turnstyle
