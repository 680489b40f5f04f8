#include "turnstyle/base/parallel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <system_error>

namespace turnstyle {

unsigned worker_count(unsigned threads, std::size_t tasks) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  return static_cast<unsigned>(std::clamp<std::size_t>(tasks, 1, threads));
}

/// How long a helper keeps polling for the next round, and the caller for the helpers' end,
/// before blocking: a loop's rounds come faster than a sleeping thread wakes up.
constexpr std::chrono::microseconds kSpin{200};

/// Polls `ready` until it holds or kSpin has passed; true when it holds.
template <typename Ready>
bool spin_until(Ready ready) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (unsigned k = 0;; ++k) {
    if (ready()) return true;
    if (k % 64 == 63 && std::chrono::steady_clock::now() > until) return false;
    std::this_thread::yield();
  }
}

/// The state a round shares between the caller and the helpers: the tasks, the next index,
/// the lowest failure, and the generation a helper waits to change. generation and stop
/// change under the mutex (so a blocked helper cannot miss them) and are read without it
/// while polling.
struct WorkerPool::Round {
  std::mutex mutex;
  std::condition_variable start, done;
  std::atomic<std::uint64_t> generation{0};
  std::atomic<bool> stop{false};
  std::atomic<unsigned> busy{0};  // helpers still in the current round
  const std::function<Status(std::size_t)>* body = nullptr;
  std::size_t count = 0;
  std::atomic<std::size_t> next{0};
  std::size_t failed_index = 0;  // guarded by mutex
  Status failed;                 // guarded by mutex

  void work() {
    for (std::size_t i = next++; i < count; i = next++) {
      Status s;
      try {
        s = (*body)(i);
      } catch (const std::exception& e) {
        s = Status(ErrorCode::kInternal, std::string("task threw: ") + e.what());
      } catch (...) {
        s = Status(ErrorCode::kInternal, "task threw");
      }
      if (s.ok()) continue;
      std::lock_guard<std::mutex> lock(mutex);
      if (i < failed_index) failed_index = i, failed = std::move(s);
    }
  }

  void helper() {
    std::uint64_t seen = 0;
    for (;;) {
      if (!spin_until([&] { return stop || generation != seen; })) {
        std::unique_lock<std::mutex> lock(mutex);
        start.wait(lock, [&] { return stop || generation != seen; });
      }
      if (stop) return;
      {
        // The round's fields were written under the mutex before generation changed.
        std::lock_guard<std::mutex> lock(mutex);
        seen = generation;
      }
      work();
      if (busy.fetch_sub(1) == 1) {
        std::lock_guard<std::mutex> lock(mutex);
        done.notify_one();
      }
    }
  }
};

WorkerPool::WorkerPool(unsigned threads) : round_(std::make_unique<Round>()) {
  const unsigned workers = worker_count(threads, static_cast<std::size_t>(-1));
  for (unsigned t = 1; t < workers; ++t) {
    try {
      helpers_.emplace_back([r = round_.get()] { r->helper(); });
    } catch (const std::system_error&) {
      break;  // fewer threads than asked: the rounds still run, on the ones there are
    }
  }
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(round_->mutex);
    round_->stop = true;
  }
  round_->start.notify_all();
  for (std::thread& t : helpers_) t.join();
}

Status WorkerPool::run(std::size_t count, const std::function<Status(std::size_t)>& body) {
  Round& r = *round_;
  const bool wake = count > 1 && !helpers_.empty();
  {
    std::lock_guard<std::mutex> lock(r.mutex);
    r.body = &body;
    r.count = count;
    r.next = 0;
    r.failed_index = count;
    r.failed = Status();
    if (wake) {
      r.busy = static_cast<unsigned>(helpers_.size());
      ++r.generation;
    }
  }
  if (wake) r.start.notify_all();
  r.work();
  if (!spin_until([&] { return r.busy == 0; })) {
    std::unique_lock<std::mutex> lock(r.mutex);
    r.done.wait(lock, [&] { return r.busy == 0; });
  }
  std::lock_guard<std::mutex> lock(r.mutex);
  if (r.failed.ok()) return Status();
  return r.failed.with_context("task " + std::to_string(r.failed_index));
}

Status parallel_for(std::size_t count, unsigned threads, const std::function<Status(std::size_t)>& body) {
  WorkerPool pool(worker_count(threads, count));
  return pool.run(count, body);
}

}  // namespace turnstyle
