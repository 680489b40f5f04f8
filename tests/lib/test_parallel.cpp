// The worker pool (parallel.h): every task once per round, the lowest failure reported, a
// thrown exception turned into a status, rounds reused, the same result at any thread count.
#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "turnstyle/base/parallel.h"

using namespace turnstyle;

TEST_CASE("worker pool: many rounds of varying size run every task exactly once") {
  for (unsigned threads : {1u, 2u, 4u, 0u}) {
    CAPTURE(threads);
    WorkerPool pool(threads);
    CHECK(pool.size() >= 1);
    if (threads > 0) CHECK(pool.size() <= threads);
    for (std::size_t count : {0u, 1u, 2u, 3u, 17u, 100u, 1u, 0u, 64u}) {
      std::vector<std::atomic<int>> runs(count);
      const Status s = pool.run(count, [&](std::size_t i) -> Status {
        ++runs[i];
        return Status();
      });
      CHECK(s.ok());
      for (std::size_t i = 0; i < count; ++i) CHECK(runs[i] == 1);
    }
  }
}

TEST_CASE("worker pool: the lowest failing task is reported, every task still runs, a throw becomes kInternal") {
  WorkerPool pool(2);
  for (int round = 0; round < 20; ++round) {
    std::atomic<int> ran{0};
    const Status s = pool.run(50, [&](std::size_t i) -> Status {
      ++ran;
      if (i == 31 || i == 7 + static_cast<std::size_t>(round)) return Status(ErrorCode::kInvalidArgument, "bad task " + std::to_string(i));
      return Status();
    });
    CHECK(ran == 50);
    CHECK(s.code() == ErrorCode::kInvalidArgument);
    const std::size_t lowest = std::min<std::size_t>(31, 7 + static_cast<std::size_t>(round));
    CHECK(s.message().find("bad task " + std::to_string(lowest)) != std::string::npos);
    CHECK(s.message().find("task " + std::to_string(lowest)) != std::string::npos);
  }
  const Status thrown = pool.run(5, [](std::size_t i) -> Status {
    if (i == 3) throw std::runtime_error("boom");
    return Status();
  });
  CHECK(thrown.code() == ErrorCode::kInternal);
  CHECK(thrown.message().find("boom") != std::string::npos);
  CHECK(pool.run(4, [](std::size_t) { return Status(); }).ok());  // the pool survives a failed round
}

TEST_CASE("parallel_for: one round, the same contract") {
  std::vector<int> out(40, 0);
  CHECK(parallel_for(out.size(), 2, [&](std::size_t i) -> Status {
          out[i] = static_cast<int>(i * i);
          return Status();
        }).ok());
  for (std::size_t i = 0; i < out.size(); ++i) CHECK(out[i] == static_cast<int>(i * i));
  const Status s = parallel_for(10, 3, [](std::size_t i) -> Status {
    return i >= 4 ? Status(ErrorCode::kLimitExceeded, "late") : Status();
  });
  CHECK(s.code() == ErrorCode::kLimitExceeded);
  CHECK(s.message().find("task 4") != std::string::npos);
  CHECK(worker_count(0, 1) == 1);
  CHECK(worker_count(8, 3) == 3);
  CHECK(worker_count(2, 0) == 1);
}
