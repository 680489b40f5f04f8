// A scanner on an emulated USB bus, for testing UsbLink through real libusb without hardware:
// a umockdev testbed holds one device (vendor interface 0, bulk OUT 0x01, bulk IN 0x81) whose
// usbfs ioctls (SUBMITURB, REAPURBNDELAY, DISCARDURB, ...) are answered by a handler that runs
// the firmware side of the protocol (ScanSender). Faults are injected at chosen URBs. Needs the
// process to run under umockdev-wrapper (LD_PRELOAD of libumockdev-preload).
#pragma once
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "turnstyle/bridge/session.h"
#include "turnstyle/bridge/usb.h"

namespace turnstyle::testing {

/// What happens to one URB. IN faults act on device → host transfers carrying a frame, OUT
/// faults on host → device transfers; `urb` counts those transfers from 0.
enum class UrbFault { kNone, kStall, kUnplug, kTimeout, kOverflow, kShort, kZeroLength, kBitFlip, kDuplicate, kOversizeLength };

struct InjectedFault {
  UrbFault fault = UrbFault::kNone;
  bool in = true;          ///< on an IN (device → host) or OUT (host → device) URB
  int urb = 0;             ///< which data URB of that direction
  std::size_t byte = 0;    ///< kBitFlip: the byte whose bit 0x10 flips (modulo the frame size)
  int replug_after_ms = -1;  ///< kUnplug: the device comes back after this long (-1: never)
};

inline constexpr std::uint16_t kEmulatedVendor = 0x1209, kEmulatedProduct = 0x0005;  // pid.codes test id

/// Whether the umockdev preload library is active (umockdev_in_mock_environment() is not
/// reliable in every sandbox, so this looks at LD_PRELOAD).
bool umockdev_preloaded();

class EmulatedScanner {
 public:
  /// A testbed with the scanner plugged in, its firmware sending `scans` (id, payload) — as
  /// one group ending with them when `group` is not 0.
  EmulatedScanner(std::vector<std::pair<std::uint64_t, std::vector<std::uint8_t>>> scans, InjectedFault fault,
                  bridge::SenderOptions sender = {}, std::uint64_t group = 0, std::string group_name = {});
  ~EmulatedScanner();
  EmulatedScanner(const EmulatedScanner&) = delete;
  EmulatedScanner& operator=(const EmulatedScanner&) = delete;

  /// Main-thread housekeeping: delivers the hotplug remove/add events an unplug or replug
  /// asked for. Call between host polls.
  void tick();
  bridge::ScanOutcome outcome(std::uint64_t scan_id) const;
  bridge::ScanOutcome group_outcome(std::uint64_t group) const;
  bool firmware_idle() const;
  bool fault_fired() const;
  bool plugged() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace turnstyle::testing
