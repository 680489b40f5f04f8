// The real transport: the scanner's vendor interface (one bulk OUT, one bulk IN endpoint)
// through libusb-1.0, as a Link. Only libusb's asynchronous API is used, and every wait is
// bounded by our own deadline: a backend that misbehaves cannot hang the host.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "turnstyle/base/status.h"
#include "turnstyle/bridge/link.h"

namespace turnstyle::bridge {

/// "libusb-1.0 MAJOR.MINOR.MICRO" of the linked libusb.
std::string usb_backend_version();

struct UsbDeviceId {
  std::uint16_t vendor = 0, product = 0;
};

/// "1d50:6150" (hexadecimal, with or without 0x) → ids; kInvalidArgument otherwise.
Result<UsbDeviceId> parse_usb_device_id(std::string_view text);
/// The inverse: "1d50:6150".
std::string format_usb_device_id(UsbDeviceId id);

struct UsbOptions {
  UsbDeviceId device;
  int interface_number = 0;
  int send_timeout_ms = 1000;        ///< libusb's timeout for one bulk OUT transfer
  int watchdog_grace_ms = 1000;      ///< our own deadline is the timeout plus this
  int reconnect_interval_ms = 250;   ///< while unplugged, how often to look for the device
  std::size_t in_transfer_bytes = 128 * 1024;  ///< one IN transfer (more than a frame)
};

/// What went wrong on the USB link last (the error class a Status from UsbLink carries).
enum class UsbFault { kNone, kNotFound, kAccess, kUnplugged, kStall, kTimeout, kOverflow, kIo };

/// "none", "not_found", "access", "unplugged", "stall", "timeout", "overflow", "io".
const char* usb_fault_name(UsbFault fault) noexcept;

/// The host end of the scanner link over libusb. Owns its libusb context (no global state).
/// receive() never blocks: it runs libusb's event handling with a zero timeout and returns a
/// completed IN transfer if one is waiting. send() submits one OUT transfer and waits for it at
/// most send_timeout_ms + watchdog_grace_ms. An unplug (ENODEV on a transfer or a hotplug
/// LEFT event) takes the link down: calls fail with kDeviceError / UsbFault::kUnplugged and
/// the link reopens the device by VID:PID once it is back. A stalled endpoint is cleared and
/// the call that met it fails with UsbFault::kStall; the data of an overflowing transfer is
/// discarded (UsbFault::kOverflow), never delivered.
class UsbLink final : public Link {
 public:
  /// Opens the first device with the id, claims the interface (detaching a kernel driver) and
  /// finds its bulk endpoints. kNotFound without such a device, kDeviceError when libusb
  /// cannot start (no USB in a container) or the device cannot be opened or claimed.
  static Result<std::unique_ptr<UsbLink>> open(const UsbOptions& options);
  ~UsbLink() override;
  UsbLink(const UsbLink&) = delete;
  UsbLink& operator=(const UsbLink&) = delete;

  Status send(std::span<const std::uint8_t> packet) override;
  Result<std::optional<Packet>> receive() override;

  bool connected() const;
  UsbFault last_fault() const;
  std::uint64_t reconnects() const;

  struct State;  // libusb handles and transfers (usb.cpp)

 private:
  explicit UsbLink(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace turnstyle::bridge
