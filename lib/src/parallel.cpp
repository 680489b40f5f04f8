#include "turnstyle/parallel.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace turnstyle {

unsigned worker_count(unsigned threads, std::size_t tasks) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  return static_cast<unsigned>(std::clamp<std::size_t>(tasks, 1, threads));
}

Status parallel_for(std::size_t count, unsigned threads, const std::function<Status(std::size_t)>& body) {
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::size_t failed_index = count;
  Status failed;
  auto worker = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      Status s;
      try {
        s = body(i);
      } catch (const std::exception& e) {
        s = Status(ErrorCode::kInternal, std::string("task threw: ") + e.what());
      } catch (...) {
        s = Status(ErrorCode::kInternal, "task threw");
      }
      if (s.ok()) continue;
      std::lock_guard<std::mutex> lock(mutex);
      if (i < failed_index) failed_index = i, failed = std::move(s);
    }
  };
  const unsigned workers = worker_count(threads, count);
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < workers; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failed.ok()) return failed;
  return failed.with_context("task " + std::to_string(failed_index));
}

}  // namespace turnstyle
