#include "turnstyle/bridge/usb.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <deque>
#include <optional>
#include <vector>

#include <libusb.h>

namespace turnstyle::bridge {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kInTransfers = 2;          // IN transfers kept submitted
constexpr int kCancelWaitMs = 500;       // how long a cancelled transfer may take to come back
constexpr unsigned char kNoEndpoint = 0xff;

ErrorCode code_of(UsbFault fault) {
  switch (fault) {
    case UsbFault::kNone: return ErrorCode::kOk;
    case UsbFault::kNotFound: return ErrorCode::kNotFound;
    case UsbFault::kTimeout: return ErrorCode::kTimeout;
    case UsbFault::kOverflow: return ErrorCode::kLimitExceeded;
    case UsbFault::kAccess:
    case UsbFault::kUnplugged:
    case UsbFault::kStall:
    case UsbFault::kIo: return ErrorCode::kDeviceError;
  }
  return ErrorCode::kDeviceError;
}

/// The fault a libusb error code (LIBUSB_ERROR_*) stands for.
UsbFault fault_of_error(int rc) {
  switch (rc) {
    case LIBUSB_ERROR_NO_DEVICE: return UsbFault::kUnplugged;
    case LIBUSB_ERROR_NOT_FOUND: return UsbFault::kNotFound;
    case LIBUSB_ERROR_ACCESS: return UsbFault::kAccess;
    case LIBUSB_ERROR_PIPE: return UsbFault::kStall;
    case LIBUSB_ERROR_TIMEOUT: return UsbFault::kTimeout;
    case LIBUSB_ERROR_OVERFLOW: return UsbFault::kOverflow;
    default: return UsbFault::kIo;
  }
}

/// The fault a finished transfer's status stands for (kNone when it completed).
UsbFault fault_of_transfer(libusb_transfer_status status) {
  switch (status) {
    case LIBUSB_TRANSFER_COMPLETED: return UsbFault::kNone;
    case LIBUSB_TRANSFER_TIMED_OUT: return UsbFault::kTimeout;
    case LIBUSB_TRANSFER_STALL: return UsbFault::kStall;
    case LIBUSB_TRANSFER_NO_DEVICE: return UsbFault::kUnplugged;
    case LIBUSB_TRANSFER_OVERFLOW: return UsbFault::kOverflow;
    default: return UsbFault::kIo;
  }
}

const char* transfer_status_name(libusb_transfer_status status) {
  switch (status) {
    case LIBUSB_TRANSFER_COMPLETED: return "completed";
    case LIBUSB_TRANSFER_ERROR: return "error";
    case LIBUSB_TRANSFER_TIMED_OUT: return "timed out";
    case LIBUSB_TRANSFER_CANCELLED: return "cancelled";
    case LIBUSB_TRANSFER_STALL: return "stall";
    case LIBUSB_TRANSFER_NO_DEVICE: return "no device";
    case LIBUSB_TRANSFER_OVERFLOW: return "overflow";
  }
  return "unknown status";
}

Status usb_error(UsbFault fault, std::string message) {
  const ErrorCode code = code_of(fault);
  // The fault class is named unless the error code already says it ("not_found", "timeout").
  const std::string name = usb_fault_name(fault);
  const std::string prefix = name == error_code_name(code) ? "USB: " : "USB " + name + ": ";
  return Status(code, prefix + std::move(message));
}

/// One OUT transfer and what became of it.
struct OutCall {
  std::vector<std::uint8_t> data;
  int done = 0;
  libusb_transfer_status status = LIBUSB_TRANSFER_ERROR;
  int actual = 0;
};

/// One IN transfer's outcome: a packet, or a fault met at that point of the stream.
struct InEvent {
  Packet packet;
  UsbFault fault = UsbFault::kNone;
  std::string message;
};

}  // namespace

struct UsbLink::State {
  UsbOptions options;
  libusb_context* ctx = nullptr;
  libusb_device_handle* handle = nullptr;
  libusb_device* device = nullptr;  // referenced while open, for the hotplug match
  unsigned char ep_in = kNoEndpoint, ep_out = kNoEndpoint;
  bool claimed = false;
  bool hotplug_registered = false;
  libusb_hotplug_callback_handle hotplug{};
  struct InSlot {
    libusb_transfer* transfer = nullptr;
    std::vector<std::uint8_t> buffer;
    bool in_flight = false;
  };
  std::vector<InSlot> in_slots;
  std::deque<InEvent> inbox;
  bool stalled_in = false;  // clear the IN halt before resubmitting
  bool down = false;        // the device is gone; reopen when it is back
  bool broken = false;      // a transfer never came back: the handle cannot be reused
  UsbFault fault = UsbFault::kNone;
  Clock::time_point next_reopen{};
  std::uint64_t reconnects = 0;

  ~State() { shut(); }

  void note(UsbFault f) {
    if (f != UsbFault::kNone) fault = f;
  }

  void go_down(UsbFault f, std::string why) {
    if (!down) inbox.push_back(InEvent{{}, f, std::move(why)});
    down = true;
    note(f);
    next_reopen = Clock::now() + std::chrono::milliseconds(options.reconnect_interval_ms);
  }

  static void in_done(libusb_transfer* t) {
    auto* self = static_cast<State*>(t->user_data);
    for (auto& slot : self->in_slots) {
      if (slot.transfer == t) slot.in_flight = false;
    }
    const UsbFault f = fault_of_transfer(t->status);
    if (t->status == LIBUSB_TRANSFER_CANCELLED) return;
    if (f == UsbFault::kNone) {
      // A zero-length packet ends a transfer and carries nothing.
      if (t->actual_length > 0) self->inbox.push_back(InEvent{Packet(t->buffer, t->buffer + t->actual_length), {}, {}});
    } else if (f == UsbFault::kUnplugged) {
      self->go_down(f, "the scanner was unplugged (IN transfer)");
      return;
    } else if (f != UsbFault::kTimeout) {
      // Overflow: the device sent more than a transfer holds; the bytes are not delivered.
      self->inbox.push_back(InEvent{{}, f, std::string("IN transfer ended with ") + transfer_status_name(t->status)});
      self->note(f);
      if (f == UsbFault::kStall) self->stalled_in = true;
    }
    if (!self->down && !self->stalled_in) self->submit_in(t);
  }

  static int LIBUSB_CALL hotplug_left(libusb_context*, libusb_device* dev, libusb_hotplug_event, void* user) {
    auto* self = static_cast<State*>(user);
    if (dev == self->device) self->go_down(UsbFault::kUnplugged, "the scanner was unplugged (hotplug event)");
    return 0;
  }

  void submit_in(libusb_transfer* t) {
    if (libusb_submit_transfer(t) == 0) {
      for (auto& slot : in_slots) {
        if (slot.transfer == t) slot.in_flight = true;
      }
    } else {
      go_down(UsbFault::kUnplugged, "IN transfer could not be submitted");
    }
  }

  /// Runs libusb's event handling for at most `ms` (0: what is ready now), or until *done.
  void pump(int ms, int* done = nullptr) {
    timeval tv{ms / 1000, (ms % 1000) * 1000};
    libusb_handle_events_timeout_completed(ctx, &tv, done);
  }

  /// Cancels the IN transfers and waits (bounded) for them to come back.
  bool drain_in() {
    for (auto& slot : in_slots) {
      if (slot.in_flight) libusb_cancel_transfer(slot.transfer);
    }
    const auto until = Clock::now() + std::chrono::milliseconds(kCancelWaitMs);
    auto any_flying = [&] { return std::any_of(in_slots.begin(), in_slots.end(), [](const InSlot& s) { return s.in_flight; }); };
    while (any_flying() && Clock::now() < until) pump(10);
    return !any_flying();
  }

  void close_device() {
    if (!handle) return;
    const bool drained = drain_in();
    for (auto& slot : in_slots) {
      // A transfer the backend never returned stays allocated: freeing it would be a use
      // after free inside libusb.
      if (!slot.in_flight) libusb_free_transfer(slot.transfer);
    }
    in_slots.clear();
    if (!drained) broken = true;
    if (claimed) libusb_release_interface(handle, options.interface_number);
    claimed = false;
    libusb_close(handle);
    handle = nullptr;
    if (device) libusb_unref_device(device);
    device = nullptr;
    stalled_in = false;
  }

  void shut() {
    close_device();
    if (hotplug_registered) libusb_hotplug_deregister_callback(ctx, hotplug);
    hotplug_registered = false;
    if (ctx && !broken) libusb_exit(ctx);
    ctx = nullptr;
  }

  /// Finds, opens and claims the device; starts the IN transfers.
  Status open_device() {
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(ctx, &list);
    if (n < 0) return usb_error(fault_of_error(static_cast<int>(n)), "cannot list devices");
    libusb_device* found = nullptr;
    for (ssize_t i = 0; i < n && !found; ++i) {
      libusb_device_descriptor d{};
      if (libusb_get_device_descriptor(list[i], &d) == 0 && d.idVendor == options.device.vendor &&
          d.idProduct == options.device.product) {
        found = libusb_ref_device(list[i]);
      }
    }
    libusb_free_device_list(list, 1);
    const std::string name = format_usb_device_id(options.device);
    const char* id = name.c_str();
    if (!found) return usb_error(UsbFault::kNotFound, std::string("no device ") + id + " is connected");
    device = found;
    Status s = claim(id);
    if (!s.ok()) {
      close_device();
      return s;
    }
    in_slots.resize(kInTransfers);
    for (auto& slot : in_slots) {
      slot.buffer.resize(options.in_transfer_bytes);
      slot.transfer = libusb_alloc_transfer(0);
      if (!slot.transfer) {
        close_device();
        return usb_error(UsbFault::kIo, "cannot allocate a transfer");
      }
      libusb_fill_bulk_transfer(slot.transfer, handle, ep_in, slot.buffer.data(), static_cast<int>(slot.buffer.size()), in_done,
                                this, 0);
      submit_in(slot.transfer);
    }
    down = false;
    return Status();
  }

  Status claim(const char* id) {
    int rc = libusb_open(device, &handle);
    if (rc != 0) {
      handle = nullptr;
      return usb_error(fault_of_error(rc), std::string("cannot open ") + id + ": " + libusb_error_name(rc));
    }
    libusb_set_auto_detach_kernel_driver(handle, 1);  // LIBUSB_ERROR_NOT_SUPPORTED is fine
    rc = libusb_claim_interface(handle, options.interface_number);
    if (rc != 0) {
      return usb_error(fault_of_error(rc), "cannot claim interface " + std::to_string(options.interface_number) + " of " + id +
                                               ": " + libusb_error_name(rc));
    }
    claimed = true;
    libusb_config_descriptor* config = nullptr;
    rc = libusb_get_active_config_descriptor(device, &config);
    if (rc != 0) return usb_error(fault_of_error(rc), std::string("cannot read the configuration of ") + id);
    ep_in = ep_out = kNoEndpoint;
    for (int i = 0; i < config->bNumInterfaces; ++i) {
      const libusb_interface& itf = config->interface[i];
      if (itf.num_altsetting < 1 || itf.altsetting[0].bInterfaceNumber != options.interface_number) continue;
      const libusb_interface_descriptor& alt = itf.altsetting[0];
      for (int e = 0; e < alt.bNumEndpoints; ++e) {
        const libusb_endpoint_descriptor& ep = alt.endpoint[e];
        if ((ep.bmAttributes & 0x3) != LIBUSB_TRANSFER_TYPE_BULK) continue;
        unsigned char& slot = (ep.bEndpointAddress & LIBUSB_ENDPOINT_IN) ? ep_in : ep_out;
        if (slot == kNoEndpoint) slot = ep.bEndpointAddress;
      }
    }
    libusb_free_config_descriptor(config);
    if (ep_in == kNoEndpoint || ep_out == kNoEndpoint) {
      return usb_error(UsbFault::kNotFound, "interface " + std::to_string(options.interface_number) + " of " + id +
                                                " has no bulk IN and bulk OUT endpoint");
    }
    return Status();
  }

  /// While down: try to reopen, at most every reconnect_interval_ms.
  void try_reopen() {
    if (!down || broken || Clock::now() < next_reopen) return;
    close_device();
    if (broken) return;
    if (open_device().ok()) {
      ++reconnects;
    } else {
      next_reopen = Clock::now() + std::chrono::milliseconds(options.reconnect_interval_ms);
    }
  }
};

std::string usb_backend_version() {
  const libusb_version* v = libusb_get_version();
  return "libusb-1.0 " + std::to_string(v->major) + "." + std::to_string(v->minor) + "." + std::to_string(v->micro);
}

Result<UsbDeviceId> parse_usb_device_id(std::string_view text) {
  auto hex16 = [](std::string_view s) -> std::optional<std::uint16_t> {
    if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) s.remove_prefix(2);
    if (s.empty() || s.size() > 4) return std::nullopt;
    unsigned value = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value, 16);
    if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
    return static_cast<std::uint16_t>(value);
  };
  const auto colon = text.find(':');
  if (colon != std::string_view::npos) {
    const auto vendor = hex16(text.substr(0, colon)), product = hex16(text.substr(colon + 1));
    if (vendor && product) return UsbDeviceId{*vendor, *product};
  }
  return Status(ErrorCode::kInvalidArgument, "a USB device is VID:PID in hexadecimal, e.g. 1d50:6150, not '" +
                                                 std::string(text) + "'");
}

std::string format_usb_device_id(UsbDeviceId id) {
  char text[16];
  std::snprintf(text, sizeof text, "%04x:%04x", id.vendor, id.product);
  return text;
}

const char* usb_fault_name(UsbFault fault) noexcept {
  switch (fault) {
    case UsbFault::kNone: return "none";
    case UsbFault::kNotFound: return "not_found";
    case UsbFault::kAccess: return "access";
    case UsbFault::kUnplugged: return "unplugged";
    case UsbFault::kStall: return "stall";
    case UsbFault::kTimeout: return "timeout";
    case UsbFault::kOverflow: return "overflow";
    case UsbFault::kIo: return "io";
  }
  return "io";
}

UsbLink::UsbLink(std::unique_ptr<State> state) : state_(std::move(state)) {}
UsbLink::~UsbLink() = default;

Result<std::unique_ptr<UsbLink>> UsbLink::open(const UsbOptions& options) {
  if (options.send_timeout_ms <= 0 || options.watchdog_grace_ms < 0 || options.in_transfer_bytes < 64 ||
      options.in_transfer_bytes > (std::size_t{1} << 24)) {
    return Status(ErrorCode::kInvalidArgument, "USB options: timeouts must be positive and transfers 64 B … 16 MiB");
  }
  auto state = std::make_unique<State>();
  state->options = options;
  const int rc = libusb_init(&state->ctx);
  if (rc != 0) {
    state->ctx = nullptr;
    return usb_error(UsbFault::kIo, std::string("libusb cannot start (is there a USB file system?): ") + libusb_error_name(rc));
  }
  TS_RETURN_IF_ERROR(state->open_device());
  if (libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG)) {
    state->hotplug_registered =
        libusb_hotplug_register_callback(state->ctx, LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT, 0, options.device.vendor,
                                         options.device.product, LIBUSB_HOTPLUG_MATCH_ANY, State::hotplug_left, state.get(),
                                         &state->hotplug) == 0;
  }
  return std::unique_ptr<UsbLink>(new UsbLink(std::move(state)));
}

Status UsbLink::send(std::span<const std::uint8_t> packet) {
  State& s = *state_;
  s.try_reopen();
  if (s.down || !s.handle) return usb_error(UsbFault::kUnplugged, "the scanner is not connected");
  libusb_transfer* t = libusb_alloc_transfer(0);
  if (!t) return usb_error(UsbFault::kIo, "cannot allocate a transfer");
  auto call = std::make_unique<OutCall>();
  call->data.assign(packet.begin(), packet.end());
  libusb_fill_bulk_transfer(
      t, s.handle, s.ep_out, call->data.data(), static_cast<int>(call->data.size()),
      [](libusb_transfer* done) {
        auto* c = static_cast<OutCall*>(done->user_data);
        c->status = done->status;
        c->actual = done->actual_length;
        c->done = 1;
      },
      call.get(), static_cast<unsigned>(s.options.send_timeout_ms));
  const int rc = libusb_submit_transfer(t);
  if (rc != 0) {
    libusb_free_transfer(t);
    const UsbFault f = fault_of_error(rc);
    if (f == UsbFault::kUnplugged) s.go_down(f, "the scanner was unplugged (OUT submit)");
    s.note(f);
    return usb_error(f, std::string("OUT transfer could not be submitted: ") + libusb_error_name(rc));
  }
  // Our own deadline: libusb's timeout plus a grace, then cancel, then give up on the handle.
  const auto deadline = Clock::now() + std::chrono::milliseconds(s.options.send_timeout_ms + s.options.watchdog_grace_ms);
  while (!call->done && Clock::now() < deadline) s.pump(10, &call->done);
  if (!call->done) {
    libusb_cancel_transfer(t);
    const auto until = Clock::now() + std::chrono::milliseconds(kCancelWaitMs);
    while (!call->done && Clock::now() < until) s.pump(10, &call->done);
  }
  if (!call->done) {
    // The backend lost the transfer: it (and its buffer) must outlive us, so both are leaked
    // and the handle is not used again.
    (void)call.release();
    s.broken = true;
    s.go_down(UsbFault::kTimeout, "the USB backend did not finish a cancelled transfer");
    return usb_error(UsbFault::kTimeout, "OUT transfer did not finish within its deadline");
  }
  const libusb_transfer_status status = call->status;
  const int actual = call->actual;
  libusb_free_transfer(t);
  const UsbFault f = fault_of_transfer(status);
  if (f == UsbFault::kNone && actual == static_cast<int>(packet.size())) return Status();
  if (f == UsbFault::kNone) {
    s.note(UsbFault::kIo);
    return usb_error(UsbFault::kIo, "short write: " + std::to_string(actual) + " of " + std::to_string(packet.size()) + " bytes");
  }
  s.note(f);
  if (f == UsbFault::kUnplugged) s.go_down(f, "the scanner was unplugged (OUT transfer)");
  if (f == UsbFault::kStall) libusb_clear_halt(s.handle, s.ep_out);
  return usb_error(f, std::string("OUT transfer ended with ") + transfer_status_name(status));
}

Result<std::optional<Packet>> UsbLink::receive() {
  State& s = *state_;
  if (s.ctx && s.handle) s.pump(0);
  if (s.stalled_in && s.handle && !s.down) {
    libusb_clear_halt(s.handle, s.ep_in);
    s.stalled_in = false;
    for (auto& slot : s.in_slots) {
      if (!slot.in_flight) s.submit_in(slot.transfer);
    }
  }
  if (!s.inbox.empty()) {
    InEvent e = std::move(s.inbox.front());
    s.inbox.pop_front();
    if (e.fault != UsbFault::kNone) return usb_error(e.fault, std::move(e.message));
    return std::optional<Packet>(std::move(e.packet));
  }
  if (s.down) {
    s.try_reopen();
    if (s.down) return usb_error(UsbFault::kUnplugged, "the scanner is not connected");
  }
  return std::optional<Packet>();
}

bool UsbLink::connected() const { return !state_->down && state_->handle != nullptr; }
UsbFault UsbLink::last_fault() const { return state_->fault; }
std::uint64_t UsbLink::reconnects() const { return state_->reconnects; }

}  // namespace turnstyle::bridge
