// The C API of turnstyle.h over SessionLoop / UsbLink (live) and the journal (recording).
#include "turnstyle.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "turnstyle/base/version.h"
#include "turnstyle/bridge/freed_memory.h"
#include "turnstyle/bridge/group_decision.h"
#include "turnstyle/bridge/scan_result.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/bridge/usb.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/io/draco.h"
#include "turnstyle/io/model_file.h"
#include "turnstyle/io/sqlite_library.h"
#include "turnstyle/store/library_model.h"
#include "turnstyle/store/library_neighbourhood.h"

struct turnstyle_model {
  std::shared_ptr<const turnstyle::ModelSource> source;  // a model held whole, or a library's neighbourhoods
};

struct turnstyle_session {
  std::shared_ptr<const turnstyle::Processor> processor;
  // One Draco decoder process for the session's scans (io::DracoWorker).
  std::shared_ptr<turnstyle::io::DracoWorker> draco = std::make_shared<turnstyle::io::DracoWorker>();
  // Live: the link, the journal and the loop (declared in the order they must be built).
  std::unique_ptr<turnstyle::bridge::UsbLink> usb;
  std::unique_ptr<turnstyle::bridge::Journal> journal;
  std::unique_ptr<turnstyle::bridge::SessionLoop> loop;
  // Recording: its scans and group ends, how far processing got, and what the groups not yet
  // decided need of the scans processed so far.
  turnstyle::bridge::JournalContents recording;
  std::size_t next_record = 0, next_group_end = 0;
  std::vector<std::optional<turnstyle::GroupMember>> members;
  std::vector<std::string> errors;
  // Group decisions asked for (none without a model).
  turnstyle::bridge::GroupDecisions decisions;
  // Results and decisions for polling, or the callbacks.
  std::deque<std::pair<std::uint64_t, std::string>> results, decided;
  turnstyle_result_fn callback = nullptr;
  turnstyle_decision_fn decision_callback = nullptr;
  void* user = nullptr;
  void* decision_user = nullptr;
  std::string last_error;

  void deliver(std::uint64_t id, const std::string& json) {
    if (callback) {
      callback(user, id, json.c_str(), json.size());
    } else {
      results.emplace_back(id, json);
    }
  }
  void deliver_decision(std::uint64_t group, const std::string& json) {
    if (decision_callback) {
      decision_callback(decision_user, group, json.c_str(), json.size());
    } else {
      decided.emplace_back(group, json);
    }
  }
  std::vector<std::string> decide(const turnstyle::bridge::SessionGroup& g) const {
    return turnstyle::bridge::group_decision_lines(g, *processor->source(), decisions);
  }
};

namespace {

using turnstyle::ErrorCode;
using turnstyle::Status;

/// A host that polls for results but never takes them stops the session's I/O beyond this
/// many waiting results (the scanner is then pushed back), so memory stays bounded.
constexpr std::size_t kMaxQueuedResults = 256;

int code(const Status& s) { return static_cast<int>(s.code()); }

int report(const Status& s, char* error, std::size_t capacity) {
  if (error && capacity > 0) {
    const std::string m = s.message();
    const std::size_t n = std::min(capacity - 1, m.size());
    std::memcpy(error, m.data(), n);
    error[n] = '\0';
  }
  return code(s);
}

/// Runs `body`, turning anything thrown into TURNSTYLE_E_INTERNAL.
template <class F>
int guarded(F&& body, char* error = nullptr, std::size_t capacity = 0) noexcept {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return report(Status(ErrorCode::kLimitExceeded, "out of memory"), error, capacity);
  } catch (const std::exception& e) {
    return report(Status(ErrorCode::kInternal, e.what()), error, capacity);
  } catch (...) {
    return report(Status(ErrorCode::kInternal, "unknown exception"), error, capacity);
  }
}

std::shared_ptr<const turnstyle::Processor> processor_for(const turnstyle_session_options& o) {
  if (o.model && o.model->source) return std::make_shared<const turnstyle::Processor>(o.model->source);
  return std::make_shared<const turnstyle::Processor>(turnstyle::FeatureOptions{});
}

turnstyle_session_options options_or_default(const turnstyle_session_options* options) {
  turnstyle_session_options o;
  turnstyle_session_options_default(&o);
  return options ? *options : o;
}

/// The group decisions the options ask for, checked against the model.
turnstyle::Result<turnstyle::bridge::GroupDecisions> decisions_for(const turnstyle_session_options& o) {
  turnstyle::bridge::GroupDecisions d;
  d.sort = o.group_sort != 0;
  d.multistep = o.group_multistep != 0;
  if (d.multistep && !d.sort) return Status(ErrorCode::kInvalidArgument, "group_multistep needs group_sort");
  if (o.group_replace && *o.group_replace) {
    TS_ASSIGN_OR_RETURN(d.replace, turnstyle::bridge::parse_function_list(o.group_replace));
  }
  TS_ASSIGN_OR_RETURN(d.strategy, turnstyle::parse_strategy(o.group_strategy ? o.group_strategy : "weighted"));
  d.top = o.group_top;
  d.threads = std::max(1u, o.workers);
  TS_RETURN_IF_ERROR(turnstyle::bridge::check_group_decisions(d, o.model && o.model->source ? &o.model->source->metric() : nullptr));
  return d;
}

/// Copies the oldest queued line (and its id) into the caller's buffer and dequeues it; a
/// buffer too small gets the length and leaves the line queued.
int take_front(std::deque<std::pair<std::uint64_t, std::string>>& queue, uint64_t* id, char* buffer, size_t capacity, size_t* length) {
  if (!id || !length || (!buffer && capacity > 0)) return static_cast<int>(ErrorCode::kInvalidArgument);
  if (queue.empty()) return static_cast<int>(ErrorCode::kNotFound);
  const auto& [front_id, json] = queue.front();
  *id = front_id;
  *length = json.size();
  if (capacity < json.size() + 1) return static_cast<int>(ErrorCode::kLimitExceeded);
  std::memcpy(buffer, json.c_str(), json.size() + 1);
  queue.pop_front();
  return TURNSTYLE_OK;
}

}  // namespace

extern "C" {

const char* turnstyle_strerror(int c) {
  if (c < 0 || c > static_cast<int>(ErrorCode::kInternal)) return "unknown_error";
  return turnstyle::error_code_name(static_cast<ErrorCode>(c));
}

const char* turnstyle_version(void) { return turnstyle::version_string(); }

int turnstyle_keep_freed_memory(void) { return turnstyle::bridge::keep_freed_memory() ? TURNSTYLE_OK : TURNSTYLE_E_UNSUPPORTED; }

int turnstyle_model_load(const char* path, turnstyle_model** out, char* error, size_t error_capacity) {
  if (!out) return report(Status(ErrorCode::kInvalidArgument, "out is NULL"), error, error_capacity);
  *out = nullptr;
  if (!path) return report(Status(ErrorCode::kInvalidArgument, "path is NULL"), error, error_capacity);
  return guarded(
      [&]() -> int {
        auto model = turnstyle::io::read_model_file(path);
        if (!model.ok()) return report(model.status(), error, error_capacity);
        *out = new turnstyle_model{std::make_shared<const turnstyle::HeldModel>(std::make_shared<const turnstyle::Model>(std::move(*model)))};
        return report(Status(), error, error_capacity);
      },
      error, error_capacity);
}

int turnstyle_model_load_library(const char* path, const char* descriptors, int spectral, uint64_t max_pairs, turnstyle_model** out,
                                 char* error, size_t error_capacity) {
  if (!out) return report(Status(ErrorCode::kInvalidArgument, "out is NULL"), error, error_capacity);
  *out = nullptr;
  if (!path) return report(Status(ErrorCode::kInvalidArgument, "path is NULL"), error, error_capacity);
  if (spectral != 0 && spectral != 1) return report(Status(ErrorCode::kInvalidArgument, "spectral must be 0 or 1"), error, error_capacity);
  return guarded(
      [&]() -> int {
        auto set = turnstyle::parse_metric_set(descriptors ? descriptors : "all");
        if (!set.ok()) return report(set.status(), error, error_capacity);
        auto store = turnstyle::io::SqliteLibrary::open(path, turnstyle::io::LibraryAccess::kReadOnly, turnstyle::io::IntegrityCheck::kOnRead);
        if (!store.ok()) return report(store.status(), error, error_capacity);
        auto learned = turnstyle::load_library_model(**store, *set, turnstyle::metric_feature_options(*set, spectral == 1));
        if (!learned.ok()) return report(learned.status().with_context(path), error, error_capacity);
        auto source = turnstyle::library_model_source(std::shared_ptr<const turnstyle::LibraryStore>(std::move(*store)), std::move(*learned),
                                                      max_pairs ? max_pairs : turnstyle::LibraryLearningOptions{}.max_pairs);
        if (!source.ok()) return report(source.status().with_context(path), error, error_capacity);
        *out = new turnstyle_model{std::move(*source)};
        return report(Status(), error, error_capacity);
      },
      error, error_capacity);
}

void turnstyle_model_free(turnstyle_model* model) { delete model; }

void turnstyle_session_options_default(turnstyle_session_options* o) {
  if (!o) return;
  o->model = nullptr;
  o->workers = 1;
  o->queue_capacity = 2;
  o->usb_interface = 0;
  o->usb_send_timeout_ms = 1000;
  o->group_sort = 0;
  o->group_multistep = 0;
  o->group_replace = nullptr;
  o->group_strategy = nullptr;
  o->group_top = 5;
}

int turnstyle_session_open_usb(uint16_t vendor, uint16_t product, const char* journal_path,
                               const turnstyle_session_options* options, turnstyle_session** out, char* error,
                               size_t error_capacity) {
  if (!out) return report(Status(ErrorCode::kInvalidArgument, "out is NULL"), error, error_capacity);
  *out = nullptr;
  if (!journal_path) return report(Status(ErrorCode::kInvalidArgument, "journal_path is NULL"), error, error_capacity);
  return guarded(
      [&]() -> int {
        const turnstyle_session_options o = options_or_default(options);
        auto decisions = decisions_for(o);
        if (!decisions.ok()) return report(decisions.status(), error, error_capacity);
        auto session = std::make_unique<turnstyle_session>();
        session->processor = processor_for(o);
        session->decisions = std::move(*decisions);
        (void)session->draco->start();  // before the first scan; a failed fork is reported again by the first decode
        // The journal first: a file that is not ours is refused before the device is opened.
        auto journal = turnstyle::bridge::Journal::open(journal_path, {}, std::string("turnstyle ") + turnstyle::version_string() + " C API");
        if (!journal.ok()) return report(journal.status(), error, error_capacity);
        session->journal = std::make_unique<turnstyle::bridge::Journal>(std::move(*journal));
        turnstyle::bridge::UsbOptions uo;
        uo.device = {vendor, product};
        uo.interface_number = o.usb_interface;
        uo.send_timeout_ms = o.usb_send_timeout_ms;
        auto usb = turnstyle::bridge::UsbLink::open(uo);
        if (!usb.ok()) return report(usb.status(), error, error_capacity);
        session->usb = std::move(*usb);
        turnstyle::bridge::SessionLoopOptions lo;
        lo.workers = std::max(1u, o.workers);
        lo.queue_capacity = std::max(1u, o.queue_capacity);
        turnstyle_session* raw = session.get();
        if (session->decisions.any()) {
          lo.decide = [raw](const turnstyle::bridge::SessionGroup& g) { return raw->decide(g); };
          lo.on_decision = [raw](std::uint64_t group, const std::string& json) { raw->deliver_decision(group, json); };
          if (session->decisions.multistep) {
            auto source = o.model->source;
            lo.member_distance = [source](const turnstyle::GroupMember& a, const turnstyle::GroupMember& b) {
              return turnstyle::member_distance(source->metric(), a, b);
            };
          }
        }
        auto processor = session->processor;
        auto draco = session->draco;
        session->loop = std::make_unique<turnstyle::bridge::SessionLoop>(
            *session->journal, *session->usb,
            [processor, draco](const turnstyle::bridge::JournalRecord& scan) {
              return turnstyle::bridge::process_scan(scan, *processor, draco->read_options());
            },
            [raw](std::uint64_t id, const std::string& json) { raw->deliver(id, json); }, lo);
        *out = session.release();
        return report(Status(), error, error_capacity);
      },
      error, error_capacity);
}

int turnstyle_session_open_recording(const char* recording_path, const turnstyle_session_options* options,
                                     turnstyle_session** out, char* error, size_t error_capacity) {
  if (!out) return report(Status(ErrorCode::kInvalidArgument, "out is NULL"), error, error_capacity);
  *out = nullptr;
  if (!recording_path) return report(Status(ErrorCode::kInvalidArgument, "recording_path is NULL"), error, error_capacity);
  return guarded(
      [&]() -> int {
        const turnstyle_session_options o = options_or_default(options);
        auto decisions = decisions_for(o);
        if (!decisions.ok()) return report(decisions.status(), error, error_capacity);
        auto contents = turnstyle::bridge::read_journal(recording_path);
        if (!contents.ok()) return report(contents.status(), error, error_capacity);
        auto session = std::make_unique<turnstyle_session>();
        session->processor = processor_for(o);
        session->decisions = std::move(*decisions);
        (void)session->draco->start();  // before the first scan; a failed fork is reported again by the first decode
        session->recording = std::move(*contents);
        session->members.resize(session->recording.records.size());
        session->errors.resize(session->recording.records.size());
        if (!session->recording.problems.empty()) session->last_error = session->recording.problems.front();
        *out = session.release();
        return report(Status(), error, error_capacity);
      },
      error, error_capacity);
}

int turnstyle_session_set_callback(turnstyle_session* s, turnstyle_result_fn callback, void* user) {
  if (!s) return static_cast<int>(ErrorCode::kInvalidArgument);
  s->callback = callback;
  s->user = user;
  return TURNSTYLE_OK;
}

int turnstyle_session_set_decision_callback(turnstyle_session* s, turnstyle_decision_fn callback, void* user) {
  if (!s) return static_cast<int>(ErrorCode::kInvalidArgument);
  s->decision_callback = callback;
  s->decision_user = user;
  return TURNSTYLE_OK;
}

int turnstyle_session_group_begin(turnstyle_session* s, const char* name, uint64_t* group_id) {
  if (!s || !group_id) return static_cast<int>(ErrorCode::kInvalidArgument);
  return guarded([&]() -> int {
    if (!s->loop) {
      s->last_error = "a recording's groups are recorded: only a live session opens groups";
      return static_cast<int>(ErrorCode::kUnsupported);
    }
    auto id = s->loop->begin_group(name ? name : "");
    if (!id.ok()) {
      s->last_error = id.status().to_string();
      return code(id.status());
    }
    *group_id = *id;
    return TURNSTYLE_OK;
  });
}

int turnstyle_session_group_end(turnstyle_session* s, uint64_t group_id) {
  if (!s) return static_cast<int>(ErrorCode::kInvalidArgument);
  return guarded([&]() -> int {
    if (!s->loop) {
      s->last_error = "a recording's groups are recorded: only a live session ends groups";
      return static_cast<int>(ErrorCode::kUnsupported);
    }
    Status st = s->loop->end_group(group_id);
    if (!st.ok()) s->last_error = st.to_string();
    return code(st);
  });
}

int turnstyle_session_poll(turnstyle_session* s, int timeout_ms) {
  if (!s || timeout_ms < 0) return static_cast<int>(ErrorCode::kInvalidArgument);
  return guarded([&]() -> int {
    if (!s->loop) {  // a recording: the groups that ended before the next scan, then that scan
      const auto& rec = s->recording;
      const std::uint64_t next_offset =
          s->next_record < rec.records.size() ? rec.records[s->next_record].file_offset : std::numeric_limits<std::uint64_t>::max();
      for (; s->next_group_end < rec.group_ends.size() && rec.group_ends[s->next_group_end].file_offset < next_offset; ++s->next_group_end) {
        const auto& end = rec.group_ends[s->next_group_end];
        if (!s->decisions.any()) continue;
        for (const std::string& line : s->decide(turnstyle::bridge::journal_group(rec, end, s->members, s->errors))) s->deliver_decision(end.group, line);
      }
      if (s->next_record < rec.records.size()) {
        const std::size_t i = s->next_record++;
        turnstyle::bridge::ProcessedScan out =
            turnstyle::bridge::process_scan(rec.records[i], *s->processor, s->draco->read_options());
        if (rec.records[i].group != 0 && s->decisions.any()) {  // kept for its group's decision
          s->members[i] = std::move(out.member);
          s->errors[i] = out.error;
        }
        s->deliver(rec.records[i].scan_id, out.json);
      }
      return TURNSTYLE_OK;
    }
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    do {
      if (s->results.size() + s->decided.size() < kMaxQueuedResults) {
        Status st = s->loop->poll();
        if (!st.ok()) {
          s->last_error = st.to_string();
          return code(st);
        }
      }
      if (timeout_ms > 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
    } while (std::chrono::steady_clock::now() < until);
    // A journal that stopped storing: scans already stored go on being processed and
    // delivered by later polls, but the host hears of it on every poll from now on.
    if (const Status& storage = s->loop->storage_error(); !storage.ok()) {
      s->last_error = storage.to_string();
      return code(storage);
    }
    return TURNSTYLE_OK;
  });
}

int turnstyle_session_next_result(turnstyle_session* s, uint64_t* scan_id, char* buffer, size_t capacity, size_t* length) {
  if (!s) return static_cast<int>(ErrorCode::kInvalidArgument);
  return take_front(s->results, scan_id, buffer, capacity, length);
}

int turnstyle_session_next_decision(turnstyle_session* s, uint64_t* group_id, char* buffer, size_t capacity, size_t* length) {
  if (!s) return static_cast<int>(ErrorCode::kInvalidArgument);
  return take_front(s->decided, group_id, buffer, capacity, length);
}

int turnstyle_session_done(const turnstyle_session* s) {
  return s && !s->loop && s->next_record >= s->recording.records.size() && s->next_group_end >= s->recording.group_ends.size() ? 1 : 0;
}

int turnstyle_session_connected(const turnstyle_session* s) {
  if (!s) return 0;
  return !s->usb || s->usb->connected() ? 1 : 0;
}

const char* turnstyle_session_last_error(const turnstyle_session* s) { return s ? s->last_error.c_str() : ""; }

void turnstyle_session_close(turnstyle_session* s) {
  if (!s) return;
  try {
    if (s->loop) s->loop->finish(5000);
  } catch (...) {
  }
  delete s;
}

}  // extern "C"
