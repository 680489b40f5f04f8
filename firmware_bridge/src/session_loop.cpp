#include "turnstyle/bridge/session_loop.h"

#include <algorithm>
#include <chrono>

#include "turnstyle/bridge/scan_result.h"

namespace turnstyle::bridge {

SessionLoop::SessionLoop(Journal& journal, Link& link, ScanProcessor process, ResultCallback on_result,
                         SessionLoopOptions options)
    : link_(link),
      process_(std::move(process)),
      on_result_(std::move(on_result)),
      options_(std::move(options)),
      receiver_(
          journal,
          [this](const JournalRecord& scan) {
            std::lock_guard<std::mutex> lock(mutex_);
            queue_.push_back(scan);
            peak_queue_ = std::max(peak_queue_, queue_.size());
            wake_.notify_one();
            return std::string();  // the result follows from a worker
          },
          [this] {
            ReceiverOptions r = options_.receiver;
            r.has_room = [this] { return has_room(); };
            return r;
          }()) {
  options_.queue_capacity = std::max<std::size_t>(options_.queue_capacity, 1);
  const unsigned n = std::max(1u, options_.workers);
  for (unsigned i = 0; i < n; ++i) workers_.emplace_back([this] { work(); });
}

SessionLoop::~SessionLoop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  room_.notify_all();
  for (auto& t : workers_) t.join();
}

bool SessionLoop::has_room() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (options_.wait_for_room) room_.wait(lock, [&] { return stopping_ || queue_.size() < options_.queue_capacity; });
  return queue_.size() < options_.queue_capacity;
}

void SessionLoop::work() {
  while (true) {
    JournalRecord scan;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      scan = std::move(queue_.front());
      queue_.pop_front();
      ++busy_workers_;
    }
    room_.notify_one();
    std::string json;
    try {
      json = process_(scan);
    } catch (const std::exception& e) {
      json = error_result_json(scan.scan_id, std::string("processing threw: ") + e.what());
    } catch (...) {
      json = error_result_json(scan.scan_id, "processing threw");
    }
    std::lock_guard<std::mutex> lock(mutex_);
    done_.emplace_back(scan.scan_id, std::move(json));
    --busy_workers_;
    ++processed_;
  }
}

Status SessionLoop::poll() {
  TS_RETURN_IF_ERROR(receiver_.poll(link_));
  std::deque<std::pair<std::uint64_t, std::string>> finished;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finished.swap(done_);
  }
  for (auto& [id, json] : finished) {
    if (json.empty()) continue;
    receiver_.send_result(link_, id, json);
    if (on_result_) on_result_(id, json);
  }
  return Status();
}

Status SessionLoop::run(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) {
    TS_RETURN_IF_ERROR(poll());
    std::this_thread::sleep_for(std::chrono::microseconds(options_.idle_sleep_us));
  }
  return Status();
}

bool SessionLoop::finish(int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (true) {
    if (!poll().ok()) return false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.empty() && busy_workers_ == 0 && done_.empty()) return true;
    }
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(options_.idle_sleep_us));
  }
}

std::uint64_t SessionLoop::processed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return processed_;
}

std::size_t SessionLoop::peak_queue() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return peak_queue_;
}

}  // namespace turnstyle::bridge
