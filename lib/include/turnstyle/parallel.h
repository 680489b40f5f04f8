// A bounded worker pool for independent tasks: the one place the core starts threads.
#pragma once
#include <cstddef>
#include <functional>
#include "turnstyle/status.h"

namespace turnstyle {

/// Worker count for a request: `threads`, or the hardware concurrency when 0, at most `tasks`
/// and at least 1.
unsigned worker_count(unsigned threads, std::size_t tasks);

/// Runs body(i) for i in [0, count) on worker_count(threads, count) threads (the caller's
/// included), tasks handed out in order. Returns the error of the lowest failing index (with
/// the index as context), or OK; a thrown exception becomes kInternal. All tasks run even
/// when one fails, so the result does not depend on scheduling.
Status parallel_for(std::size_t count, unsigned threads, const std::function<Status(std::size_t)>& body);

}  // namespace turnstyle
