/* A host application in C using turnstyle.h: replays a recording twice (results by callback,
 * then by polling into a caller-owned buffer that starts too small), optionally with a model,
 * and checks that a missing recording, a missing scanner and a file that is not a journal are
 * error codes with messages (the file left as it was).
 * Usage: replay_c RECORDING [MODEL]. Exit code 0 when everything behaved. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "turnstyle.h"

struct tally {
  int results;
  int errors;
};

static void on_result(void* user, uint64_t scan_id, const char* json, size_t length) {
  struct tally* t = (struct tally*)user;
  t->results += 1;
  if (strstr(json, "\"error\"")) t->errors += 1;
  printf("callback: scan %llu, %zu bytes: %.100s\n", (unsigned long long)scan_id, length, json);
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s RECORDING [MODEL]\n", argv[0]);
    return 2;
  }
  char error[512];
  turnstyle_session* session = NULL;
  printf("turnstyle %s\n", turnstyle_version());
  /* A host that runs scans back to back keeps its freed memory for the next ones (opt-in). */
  {
    /* OK, or UNSUPPORTED under an allocator without the setting (a sanitizer's, musl's);
     * test_session checks what it does. */
    const int kept = turnstyle_keep_freed_memory();
    if (kept != TURNSTYLE_OK && kept != TURNSTYLE_E_UNSUPPORTED) return 1;
    printf("freed memory kept: %s\n", turnstyle_strerror(kept));
  }

  /* Bad input is an error code and a message, never a crash. */
  if (turnstyle_session_open_recording(NULL, NULL, &session, error, sizeof error) != TURNSTYLE_E_INVALID_ARGUMENT) return 1;
  if (turnstyle_session_open_recording("x", NULL, NULL, NULL, 0) != TURNSTYLE_E_INVALID_ARGUMENT) return 1;
  if (turnstyle_model_load("/nonexistent.model", NULL, NULL, 0) != TURNSTYLE_E_INVALID_ARGUMENT) return 1;
  if (turnstyle_session_poll(NULL, 0) != TURNSTYLE_E_INVALID_ARGUMENT) return 1;
  if (turnstyle_session_set_callback(NULL, NULL, NULL) != TURNSTYLE_E_INVALID_ARGUMENT) return 1;
  if (turnstyle_session_set_decision_callback(NULL, NULL, NULL) != TURNSTYLE_E_INVALID_ARGUMENT) return 1;
  uint64_t group_id = 0;
  size_t length = 0;
  if (turnstyle_session_group_begin(NULL, "set", &group_id) != TURNSTYLE_E_INVALID_ARGUMENT) return 1;
  if (turnstyle_session_group_end(NULL, 1) != TURNSTYLE_E_INVALID_ARGUMENT) return 1;
  if (turnstyle_session_next_decision(NULL, &group_id, NULL, 0, &length) != TURNSTYLE_E_INVALID_ARGUMENT) return 1;
  if (strcmp(turnstyle_strerror(999), "unknown_error") != 0 || strcmp(turnstyle_strerror(TURNSTYLE_OK), "ok") != 0) return 1;
  turnstyle_session_close(NULL);
  turnstyle_model* no_model = NULL;
  if (turnstyle_model_load("/nonexistent.model", &no_model, error, 4) == TURNSTYLE_OK || no_model || strlen(error) != 3) {
    return fprintf(stderr, "a missing model loaded, or its message overflowed the buffer\n"), 1;
  }
  int rc = turnstyle_session_open_recording("/nonexistent/recording.journal", NULL, &session, error, sizeof error);
  if (rc == TURNSTYLE_OK || session != NULL || error[0] == '\0') return fprintf(stderr, "a missing recording opened\n"), 1;
  printf("missing recording: %s: %s\n", turnstyle_strerror(rc), error);
  rc = turnstyle_session_open_usb(0x1209, 0x0005, "unused.journal", NULL, &session, error, sizeof error);
  if (rc != TURNSTYLE_E_NOT_FOUND && rc != TURNSTYLE_E_DEVICE) return fprintf(stderr, "no scanner, but rc %d\n", rc), 1;
  printf("missing scanner: %s: %s\n", turnstyle_strerror(rc), error);
  /* A file that is not a journal is refused by both doors and left byte-identical. */
  static const char foreign_text[] = "solid not_a_journal\nendsolid\n";
  FILE* f = fopen("foreign.stl", "wb");
  if (!f || fwrite(foreign_text, 1, sizeof foreign_text - 1, f) != sizeof foreign_text - 1 || fclose(f) != 0) return 1;
  rc = turnstyle_session_open_usb(0x1209, 0x0005, "foreign.stl", NULL, &session, error, sizeof error);
  if (rc != TURNSTYLE_E_PARSE || session) return fprintf(stderr, "a foreign journal: rc %d\n", rc), 1;
  printf("foreign journal: %s: %s\n", turnstyle_strerror(rc), error);
  rc = turnstyle_session_open_recording("foreign.stl", NULL, &session, error, sizeof error);
  if (rc != TURNSTYLE_E_PARSE || session) return fprintf(stderr, "a foreign recording: rc %d\n", rc), 1;
  char after[sizeof foreign_text + 16];
  f = fopen("foreign.stl", "rb");
  const size_t got = f ? fread(after, 1, sizeof after, f) : 0;
  if (f) fclose(f);
  if (got != sizeof foreign_text - 1 || memcmp(after, foreign_text, got) != 0) return fprintf(stderr, "the foreign file changed\n"), 1;
  remove("foreign.stl");

  turnstyle_session_options options;
  turnstyle_session_options_default(&options);
  options.group_sort = 1;  /* decisions need a model */
  if (turnstyle_session_open_recording(argv[1], &options, &session, error, sizeof error) != TURNSTYLE_E_INVALID_ARGUMENT || session) {
    return fprintf(stderr, "group_sort without a model was not refused\n"), 1;
  }
  printf("decisions without a model: %s\n", error);
  options.group_sort = 0;
  turnstyle_model* model = NULL;
  if (argc > 2) {
    rc = turnstyle_model_load(argv[2], &model, error, sizeof error);
    if (rc != TURNSTYLE_OK) return fprintf(stderr, "model: %s\n", error), 1;
    options.model = model;
  }

  /* Pass 1: results by callback. */
  struct tally by_callback = {0, 0};
  rc = turnstyle_session_open_recording(argv[1], &options, &session, error, sizeof error);
  if (rc != TURNSTYLE_OK) return fprintf(stderr, "open: %s\n", error), 1;
  turnstyle_session_set_callback(session, on_result, &by_callback);
  while (!turnstyle_session_done(session)) {
    rc = turnstyle_session_poll(session, 0);
    if (rc != TURNSTYLE_OK) {
      return fprintf(stderr, "poll: %s: %s\n", turnstyle_strerror(rc), turnstyle_session_last_error(session)), 1;
    }
  }
  turnstyle_session_close(session);

  /* Pass 2: results by polling; the buffer grows when a result does not fit. */
  int polled = 0;
  size_t capacity = 8;
  char* buffer = malloc(capacity);
  rc = turnstyle_session_open_recording(argv[1], &options, &session, error, sizeof error);
  if (rc != TURNSTYLE_OK || !buffer) return fprintf(stderr, "open: %s\n", error), 1;
  while (!turnstyle_session_done(session)) {
    if (turnstyle_session_poll(session, 0) != TURNSTYLE_OK) return 1;
    for (;;) {
      uint64_t scan_id = 0;
      size_t length = 0;
      rc = turnstyle_session_next_result(session, &scan_id, buffer, capacity, &length);
      if (rc == TURNSTYLE_E_NOT_FOUND) break;
      if (rc == TURNSTYLE_E_LIMIT_EXCEEDED) {
        char* bigger = realloc(buffer, length + 1);
        if (!bigger) return 1;
        buffer = bigger;
        capacity = length + 1;
        continue;
      }
      if (rc != TURNSTYLE_OK || strlen(buffer) != length) return fprintf(stderr, "next_result: %s\n", turnstyle_strerror(rc)), 1;
      polled += 1;
      if (model && !strstr(buffer, "\"style\"")) return fprintf(stderr, "no label with a model: %s\n", buffer), 1;
    }
  }
  turnstyle_session_close(session);
  free(buffer);
  turnstyle_model_free(model);
  printf("%d results by callback (%d errors), %d by polling\n", by_callback.results, by_callback.errors, polled);
  return by_callback.results > 0 && by_callback.results == polled ? 0 : 1;
}
