/* turnstyle — the host C API.
 *
 * A session receives scans (live from the scanner over USB, or from a recording: the journal
 * `turnstyle record` or `serve` wrote) and turns each into a result: one JSON line of the
 * "scan result" schema in docs/json.md, labelled by style and function when a model is
 * loaded. Scans belong to groups (a chess set on the turntable, one patient's mouth): the
 * scanner's, or the host's (turnstyle_session_group_begin/end). When a group ends and its scans
 * are processed, the decisions the options ask for follow — "group_sort" and "group_replace"
 * JSON lines (docs/json.md) — by their own callback or poll. Results come by callback or by
 * polling, on the thread that calls
 * turnstyle_session_poll. Every function returns an error code (TURNSTYLE_OK = 0) and never
 * lets an exception through; turnstyle_strerror names a code, turnstyle_session_last_error
 * gives the message of a session's last failure. Objects are created by the library and freed
 * by its *_free / *_close functions; strings handed to a callback live until it returns;
 * results are copied into caller-owned buffers. A session is used by one thread at a time.
 */
#ifndef TURNSTYLE_H
#define TURNSTYLE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Error codes: the same numbers as turnstyle::ErrorCode. */
enum {
  TURNSTYLE_OK = 0,
  TURNSTYLE_E_INVALID_ARGUMENT = 1,
  TURNSTYLE_E_PARSE = 2,
  TURNSTYLE_E_UNSUPPORTED = 3,
  TURNSTYLE_E_LIMIT_EXCEEDED = 4, /* also: a result does not fit the caller's buffer */
  TURNSTYLE_E_IO = 5,
  TURNSTYLE_E_NOT_FOUND = 6,      /* also: no result is waiting (polling) */
  TURNSTYLE_E_DEGENERATE_INPUT = 7,
  TURNSTYLE_E_NUMERICAL = 8,
  TURNSTYLE_E_NOT_CONVERGED = 9,
  TURNSTYLE_E_TIMEOUT = 10,
  TURNSTYLE_E_DEVICE = 11,        /* USB: unplugged, stalled, cannot claim */
  TURNSTYLE_E_CORRUPTED = 12,
  TURNSTYLE_E_INTERNAL = 13
};

/* A short stable name of an error code ("ok", "not_found", ...); never NULL. */
const char* turnstyle_strerror(int code);
/* "MAJOR.MINOR.PATCH". */
const char* turnstyle_version(void);
/* Opt-in, process-wide: makes the allocator keep freed memory for the next scans (glibc's
 * M_MMAP_THRESHOLD 32 MiB and M_TRIM_THRESHOLD 256 MiB) instead of returning each scan's arrays
 * to the system, which then faults them in again (a third of a 100k-vertex scan on some hosts).
 * The library never does this itself; call it once, before starting threads, if the process
 * is yours to tune. TURNSTYLE_E_UNSUPPORTED where the allocator has no such setting. */
int turnstyle_keep_freed_memory(void);

typedef struct turnstyle_model turnstyle_model;
typedef struct turnstyle_session turnstyle_session;

/* Every open/load takes an optional caller-owned buffer for the error message (NULL, 0: none);
 * the message is cut to fit and always NUL-terminated. */

/* Loads and validates a model file (`turnstyle train`). On error *out is NULL. */
int turnstyle_model_load(const char* path, turnstyle_model** out, char* error, size_t error_capacity);
/* Opens a shape library (`turnstyle library`, SQLite) with the metric `turnstyle library learn`
 * kept for `descriptors` ("outline", "3d", "all" or "spectral"; NULL: "all") and `spectral`
 * (0 or 1), as `serve --library` does. With the signature index `library learn` built, each scan
 * and each group is classified and decided against the library's styles nearest to it
 * (docs/library.md), a multi-step sort within `max_pairs` pairs (0: 100000); the file is then
 * read while the model lives. Without an index its labelled shapes are held as a
 * model as it is now, at most `max_pairs` pairs (more is TURNSTYLE_E_LIMIT_EXCEEDED). Nothing
 * learned for those options is TURNSTYLE_E_NOT_FOUND. On error *out is NULL. */
int turnstyle_model_load_library(const char* path, const char* descriptors, int spectral, uint64_t max_pairs, turnstyle_model** out,
                                 char* error, size_t error_capacity);
void turnstyle_model_free(turnstyle_model* model);

/* Session settings; turnstyle_session_options_default fills in the defaults. */
typedef struct turnstyle_session_options {
  const turnstyle_model* model; /* NULL: features only, no labels; must outlive the session */
  unsigned workers;             /* processing threads of a USB session (default 1) */
  unsigned queue_capacity;      /* stored scans waiting for processing (default 2) */
  int usb_interface;            /* the scanner's vendor interface (default 0) */
  int usb_send_timeout_ms;      /* one bulk OUT transfer (default 1000) */
  /* Decisions when a group ends (they need a model): */
  int group_sort;               /* nonzero: a group_sort line (default 0) */
  int group_multistep;          /* nonzero: sort multi-step, §7.2.2.1 (default 0) */
  const char* group_replace;    /* missing functions, comma-separated: a group_replace line each (NULL: none) */
  const char* group_strategy;   /* "average", "weighted" or "best" (NULL: weighted) */
  unsigned group_top;           /* candidates per missing function (default 5) */
} turnstyle_session_options;

void turnstyle_session_options_default(turnstyle_session_options* options);

/* A live session with the scanner VENDOR:PRODUCT; every scan is journaled to journal_path
 * before it is acknowledged. The journal is created, or appended to when it is a turnstyle
 * journal; any other file is refused and left byte-identical (TURNSTYLE_E_PARSE;
 * TURNSTYLE_E_UNSUPPORTED for a journal of another format), and so is a journal another
 * session is writing (TURNSTYLE_E_IO, naming its process). TURNSTYLE_E_NOT_FOUND without such
 * a device. */
int turnstyle_session_open_usb(uint16_t vendor, uint16_t product, const char* journal_path,
                               const turnstyle_session_options* options, turnstyle_session** out, char* error,
                               size_t error_capacity);
/* A session over a recording (a journal; any other file is refused): each poll processes the
 * next recorded scan. */
int turnstyle_session_open_recording(const char* recording_path, const turnstyle_session_options* options,
                                     turnstyle_session** out, char* error, size_t error_capacity);

/* Called with each result (NUL-terminated JSON, also its length) during turnstyle_session_poll.
 * With a callback set, results are not queued for turnstyle_session_next_result. */
typedef void (*turnstyle_result_fn)(void* user, uint64_t scan_id, const char* json, size_t json_length);
int turnstyle_session_set_callback(turnstyle_session* session, turnstyle_result_fn callback, void* user);

/* Called with each group decision line during turnstyle_session_poll (and group_end); with it
 * set, decisions are not queued for turnstyle_session_next_decision. */
typedef void (*turnstyle_decision_fn)(void* user, uint64_t group_id, const char* json, size_t json_length);
int turnstyle_session_set_decision_callback(turnstyle_session* session, turnstyle_decision_fn callback, void* user);

/* Opens a group of the host's (name: its style — the set, the patient — or NULL): scans stored
 * from now on whose scanner names no group of its own belong to it; *group_id receives its id.
 * A group of the host's that is open is ended first. Live sessions only
 * (TURNSTYLE_E_UNSUPPORTED for a recording: its groups are recorded). */
int turnstyle_session_group_begin(turnstyle_session* session, const char* name, uint64_t* group_id);
/* Ends a group — the host's, or a scanner's whose end did not come — journaling its end; its
 * decisions follow once its stored scans are processed. An ended group is fine;
 * TURNSTYLE_E_NOT_FOUND for a host group that was never opened. */
int turnstyle_session_group_end(turnstyle_session* session, uint64_t group_id);

/* Does the session's work for about timeout_ms at most (0: what is ready now): USB I/O and
 * finished results and decisions, or the next scan of a recording (and the decisions of the
 * groups that ended before it). An unplugged scanner is not an error here
 * (the session waits for it; see turnstyle_session_connected). Once the journal could not
 * store a scan (disk full: TURNSTYLE_E_IO), every poll returns that error — the scan was
 * not acknowledged and the scanner keeps it — while the scans already stored go on being
 * processed and delivered. */
int turnstyle_session_poll(turnstyle_session* session, int timeout_ms);

/* The oldest queued result: copies its JSON with a terminating NUL into buffer and sets
 * *scan_id and *length (without the NUL). TURNSTYLE_E_NOT_FOUND when none is waiting;
 * TURNSTYLE_E_LIMIT_EXCEEDED when capacity < *length + 1 (the result stays queued). */
int turnstyle_session_next_result(turnstyle_session* session, uint64_t* scan_id, char* buffer, size_t capacity,
                                  size_t* length);

/* The oldest queued decision line, as turnstyle_session_next_result (*group_id: its group). */
int turnstyle_session_next_decision(turnstyle_session* session, uint64_t* group_id, char* buffer, size_t capacity,
                                    size_t* length);

/* 1 when a recording has been processed to its end, its groups decided (never for USB), else 0. */
int turnstyle_session_done(const turnstyle_session* session);
/* 1 while the scanner is connected (always for a recording). */
int turnstyle_session_connected(const turnstyle_session* session);
/* The message of the session's last error ("" if none); valid until the next call. */
const char* turnstyle_session_last_error(const turnstyle_session* session);
/* Processes what is already stored (bounded wait), then frees everything. NULL is fine. */
void turnstyle_session_close(turnstyle_session* session);

#ifdef __cplusplus
}
#endif

#endif /* TURNSTYLE_H */
