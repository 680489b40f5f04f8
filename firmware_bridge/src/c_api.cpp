// The C API of turnstyle.h over SessionLoop / UsbLink (live) and the journal (recording).
#include "turnstyle.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <memory>
#include <string>
#include <thread>

#include "turnstyle/bridge/scan_result.h"
#include "turnstyle/bridge/session_loop.h"
#include "turnstyle/version.h"
#include "turnstyle/bridge/usb.h"
#include "turnstyle/io/model_file.h"
#include "turnstyle/model.h"
#include "turnstyle/version.h"

struct turnstyle_model {
  std::shared_ptr<const turnstyle::Model> model;
};

struct turnstyle_session {
  std::shared_ptr<const turnstyle::Processor> processor;
  // Live: the link, the journal and the loop (declared in the order they must be built).
  std::unique_ptr<turnstyle::bridge::UsbLink> usb;
  std::unique_ptr<turnstyle::bridge::Journal> journal;
  std::unique_ptr<turnstyle::bridge::SessionLoop> loop;
  // Recording: its scans and how far processing got.
  std::vector<turnstyle::bridge::JournalRecord> records;
  std::size_t next_record = 0;
  // Results for polling, or the callback.
  std::deque<std::pair<std::uint64_t, std::string>> results;
  turnstyle_result_fn callback = nullptr;
  void* user = nullptr;
  std::string last_error;

  void deliver(std::uint64_t id, const std::string& json) {
    if (callback) {
      callback(user, id, json.c_str(), json.size());
    } else {
      results.emplace_back(id, json);
    }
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
  if (o.model && o.model->model) return std::make_shared<const turnstyle::Processor>(o.model->model);
  return std::make_shared<const turnstyle::Processor>(turnstyle::FeatureOptions{});
}

turnstyle_session_options options_or_default(const turnstyle_session_options* options) {
  turnstyle_session_options o;
  turnstyle_session_options_default(&o);
  return options ? *options : o;
}

}  // namespace

extern "C" {

const char* turnstyle_strerror(int c) {
  if (c < 0 || c > static_cast<int>(ErrorCode::kInternal)) return "unknown_error";
  return turnstyle::error_code_name(static_cast<ErrorCode>(c));
}

const char* turnstyle_version(void) { return turnstyle::version_string(); }

int turnstyle_model_load(const char* path, turnstyle_model** out, char* error, size_t error_capacity) {
  if (!out) return report(Status(ErrorCode::kInvalidArgument, "out is NULL"), error, error_capacity);
  *out = nullptr;
  if (!path) return report(Status(ErrorCode::kInvalidArgument, "path is NULL"), error, error_capacity);
  return guarded(
      [&]() -> int {
        auto model = turnstyle::io::read_model_file(path);
        if (!model.ok()) return report(model.status(), error, error_capacity);
        *out = new turnstyle_model{std::make_shared<const turnstyle::Model>(std::move(*model))};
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
        auto session = std::make_unique<turnstyle_session>();
        session->processor = processor_for(o);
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
        auto processor = session->processor;
        session->loop = std::make_unique<turnstyle::bridge::SessionLoop>(
            *session->journal, *session->usb,
            [processor](const turnstyle::bridge::JournalRecord& scan) { return turnstyle::bridge::scan_result_json(scan, *processor); },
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
        auto contents = turnstyle::bridge::read_journal(recording_path);
        if (!contents.ok()) return report(contents.status(), error, error_capacity);
        auto session = std::make_unique<turnstyle_session>();
        session->processor = processor_for(o);
        session->records = std::move(contents->records);
        if (!contents->problems.empty()) session->last_error = contents->problems.front();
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

int turnstyle_session_poll(turnstyle_session* s, int timeout_ms) {
  if (!s || timeout_ms < 0) return static_cast<int>(ErrorCode::kInvalidArgument);
  return guarded([&]() -> int {
    if (!s->loop) {  // a recording: the next scan
      if (s->next_record < s->records.size()) {
        const auto& r = s->records[s->next_record++];
        s->deliver(r.scan_id, turnstyle::bridge::scan_result_json(r, *s->processor));
      }
      return TURNSTYLE_OK;
    }
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    do {
      if (s->results.size() < kMaxQueuedResults) {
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
  if (!s || !scan_id || !length || (!buffer && capacity > 0)) return static_cast<int>(ErrorCode::kInvalidArgument);
  if (s->results.empty()) return static_cast<int>(ErrorCode::kNotFound);
  const auto& [id, json] = s->results.front();
  *scan_id = id;
  *length = json.size();
  if (capacity < json.size() + 1) return static_cast<int>(ErrorCode::kLimitExceeded);
  std::memcpy(buffer, json.c_str(), json.size() + 1);
  s->results.pop_front();
  return TURNSTYLE_OK;
}

int turnstyle_session_done(const turnstyle_session* s) {
  return s && !s->loop && s->next_record >= s->records.size() ? 1 : 0;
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
