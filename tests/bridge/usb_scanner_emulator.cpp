#include "usb_scanner_emulator.h"

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <string_view>

#include <linux/ioctl.h>
#include <linux/usbdevice_fs.h>
#include <umockdev.h>

namespace turnstyle::testing {
namespace {

using Clock = std::chrono::steady_clock;

/// Device, configuration, interface and two bulk endpoint descriptors, as sysfs shows them.
std::string descriptor_hex() {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "12010002000000" "40" "%02x%02x" "%02x%02x" "0001" "010203" "01"  // device
                "09022000010100" "8032"                                          // config, 32 bytes
                "090400000" "2ff0000" "00"                                        // interface 0, 2 endpoints, vendor class
                "07050102" "0002" "00"                                           // bulk OUT 0x01, 512
                "07058102" "0002" "00",                                          // bulk IN 0x81, 512
                kEmulatedVendor & 0xff, kEmulatedVendor >> 8, kEmulatedProduct & 0xff, kEmulatedProduct >> 8);
  return buf;
}

/// The firmware's side of the wire: frames it sends wait for the host's IN URBs.
class FirmwareLink final : public bridge::Link {
 public:
  Status send(std::span<const std::uint8_t> packet) override {
    if (!plugged) return Status(ErrorCode::kDeviceError, "unplugged");
    to_host.emplace_back(packet.begin(), packet.end());
    return Status();
  }
  Result<std::optional<bridge::Packet>> receive() override {
    if (!plugged) return Status(ErrorCode::kDeviceError, "unplugged");
    if (from_host.empty()) return std::optional<bridge::Packet>();
    bridge::Packet p = std::move(from_host.front());
    from_host.pop_front();
    return std::optional<bridge::Packet>(std::move(p));
  }
  std::deque<bridge::Packet> to_host, from_host;
  bool plugged = true;
};

}  // namespace

bool umockdev_preloaded() {
  const char* preload = std::getenv("LD_PRELOAD");
  return preload && std::string_view(preload).find("libumockdev-preload") != std::string_view::npos;
}

struct EmulatedScanner::Impl {
  UMockdevTestbed* testbed = nullptr;
  UMockdevIoctlBase* handler = nullptr;
  mutable std::mutex mutex;  // the handler runs on umockdev's thread
  bridge::ScanSender sender;
  FirmwareLink firmware;
  InjectedFault fault;
  bool fired = false;
  int in_count = 0, out_count = 0;
  std::deque<UMockdevIoctlData*> pending_in, stuck_out, reapable;  // referenced URB structs
  bool remove_due = false, add_due = false;
  Clock::time_point replug_at{};

  Impl(InjectedFault f, bridge::SenderOptions o) : sender(o), fault(f) {}

  static usbdevfs_urb* urb_of(UMockdevIoctlData* d) { return reinterpret_cast<usbdevfs_urb*>(d->data); }

  void finish(UMockdevIoctlData* d, int status, int actual) {
    urb_of(d)->status = status;
    urb_of(d)->actual_length = actual;
    reapable.push_back(d);
  }

  bool fires(bool in, int index, UrbFault kind) {
    if (fault.fault != kind || fault.in != in || fault.urb != index || fired) return false;
    fired = true;
    return true;
  }

  void unplug() {
    firmware.plugged = false;
    firmware.to_host.clear();
    firmware.from_host.clear();
    for (UMockdevIoctlData* d : pending_in) finish(d, -ENODEV, 0);
    pending_in.clear();
    for (UMockdevIoctlData* d : stuck_out) finish(d, -ENODEV, 0);
    stuck_out.clear();
    remove_due = true;
    if (fault.replug_after_ms >= 0) replug_at = Clock::now() + std::chrono::milliseconds(fault.replug_after_ms);
  }

  /// Hands the firmware's frames to waiting IN URBs, applying an IN fault where it is due.
  void fill_in_urbs() {
    while (firmware.plugged && !pending_in.empty() && !firmware.to_host.empty()) {
      UMockdevIoctlData* d = pending_in.front();
      pending_in.pop_front();
      bridge::Packet p = std::move(firmware.to_host.front());
      firmware.to_host.pop_front();
      const int index = in_count++;
      usbdevfs_urb* urb = urb_of(d);
      const auto room = static_cast<std::size_t>(urb->buffer_length);
      if (fires(true, index, UrbFault::kStall)) {
        finish(d, -EPIPE, 0);
        continue;
      }
      if (fires(true, index, UrbFault::kUnplug)) {
        pending_in.push_front(d);
        unplug();
        return;
      }
      if (fires(true, index, UrbFault::kOverflow)) {
        std::memcpy(urb->buffer, p.data(), std::min(room, p.size()));
        finish(d, -EOVERFLOW, static_cast<int>(std::min(room, p.size())));
        continue;
      }
      if (fires(true, index, UrbFault::kZeroLength)) {
        finish(d, 0, 0);
        continue;
      }
      if (fires(true, index, UrbFault::kShort)) p.resize(p.size() / 2);
      if (fires(true, index, UrbFault::kBitFlip)) p[fault.byte % p.size()] ^= 0x10;
      if (fires(true, index, UrbFault::kOversizeLength) && p.size() >= 16) {
        p[12] = 0xff, p[13] = 0xff, p[14] = 0xff, p[15] = 0x7f;  // declared payload length 2 GiB
      }
      if (fires(true, index, UrbFault::kDuplicate)) firmware.to_host.push_front(p);
      if (p.size() > room) {  // never happens with the host's 128 KiB transfers
        finish(d, -EOVERFLOW, static_cast<int>(room));
        continue;
      }
      std::memcpy(urb->buffer, p.data(), p.size());
      finish(d, 0, static_cast<int>(p.size()));
    }
  }

  gboolean submit(UMockdevIoctlClient* client, UMockdevIoctlData* arg) {
    if (!firmware.plugged) {
      umockdev_ioctl_client_complete(client, -1, ENODEV);
      return TRUE;
    }
    UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(usbdevfs_urb), nullptr);
    if (!d) return FALSE;
    usbdevfs_urb* urb = urb_of(d);
    if (urb->type != USBDEVFS_URB_TYPE_BULK) {
      g_object_unref(d);
      umockdev_ioctl_client_complete(client, -1, EINVAL);
      return TRUE;
    }
    if (urb->endpoint & 0x80) {
      pending_in.push_back(d);
      umockdev_ioctl_client_complete(client, 0, 0);
      fill_in_urbs();
      return TRUE;
    }
    const int index = out_count++;
    if (fires(false, index, UrbFault::kUnplug)) {
      g_object_unref(d);
      unplug();
      umockdev_ioctl_client_complete(client, -1, ENODEV);
      return TRUE;
    }
    umockdev_ioctl_client_complete(client, 0, 0);
    if (fires(false, index, UrbFault::kTimeout)) {
      stuck_out.push_back(d);  // never completes: libusb's timeout discards it
      return TRUE;
    }
    if (fires(false, index, UrbFault::kStall)) {
      finish(d, -EPIPE, 0);
      return TRUE;
    }
    const auto* bytes = static_cast<const std::uint8_t*>(urb->buffer);
    bridge::Packet p(bytes, bytes + urb->buffer_length);
    if (fires(false, index, UrbFault::kBitFlip) && !p.empty()) p[fault.byte % p.size()] ^= 0x10;
    firmware.from_host.push_back(std::move(p));
    finish(d, 0, urb->buffer_length);
    return TRUE;
  }

  gboolean reap(UMockdevIoctlClient* client, UMockdevIoctlData* arg) {
    if (firmware.plugged) {
      sender.poll(firmware);  // the firmware runs whenever the host looks for completions
      fill_in_urbs();
    }
    if (reapable.empty()) {
      umockdev_ioctl_client_complete(client, -1, firmware.plugged ? EAGAIN : ENODEV);
      return TRUE;
    }
    UMockdevIoctlData* d = reapable.front();
    reapable.pop_front();
    UMockdevIoctlData* slot = umockdev_ioctl_data_resolve(arg, 0, sizeof(void*), nullptr);
    umockdev_ioctl_data_set_ptr(slot, 0, d);
    g_object_unref(slot);
    g_object_unref(d);
    umockdev_ioctl_client_complete(client, 0, 0);
    return TRUE;
  }

  gboolean discard(UMockdevIoctlClient* client, UMockdevIoctlData* arg) {
    const auto address = reinterpret_cast<gulong>(arg->data ? *reinterpret_cast<void**>(arg->data) : nullptr);
    for (auto* list : {&pending_in, &stuck_out}) {
      for (auto it = list->begin(); it != list->end(); ++it) {
        if ((*it)->client_addr != address) continue;
        UMockdevIoctlData* d = *it;
        list->erase(it);
        finish(d, -ENOENT, 0);
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      }
    }
    umockdev_ioctl_client_complete(client, -1, EINVAL);
    return TRUE;
  }

  static gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer user) {
    auto* self = static_cast<Impl*>(user);
    std::lock_guard<std::mutex> lock(self->mutex);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    switch (umockdev_ioctl_client_get_request(client)) {
      case USBDEVFS_GET_CAPABILITIES: {
        UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(std::uint32_t), nullptr);
        *reinterpret_cast<std::uint32_t*>(d->data) = USBDEVFS_CAP_BULK_SCATTER_GATHER | USBDEVFS_CAP_NO_PACKET_SIZE_LIM |
                                                     USBDEVFS_CAP_REAP_AFTER_DISCONNECT | USBDEVFS_CAP_ZERO_PACKET;
        g_object_unref(d);
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      }
      case USBDEVFS_GETDRIVER:
        umockdev_ioctl_client_complete(client, -1, ENODATA);  // no kernel driver bound
        return TRUE;
      case USBDEVFS_CLAIMINTERFACE:
      case USBDEVFS_RELEASEINTERFACE:
      case USBDEVFS_DISCONNECT_CLAIM:
      case USBDEVFS_CLEAR_HALT:
      case USBDEVFS_RESETEP:
      case USBDEVFS_RESET:
      case USBDEVFS_SETINTERFACE:
        umockdev_ioctl_client_complete(client, self->firmware.plugged ? 0 : -1, self->firmware.plugged ? 0 : ENODEV);
        return TRUE;
      case USBDEVFS_SUBMITURB: return self->submit(client, arg);
      case USBDEVFS_REAPURB:
      case USBDEVFS_REAPURBNDELAY: return self->reap(client, arg);
      case USBDEVFS_DISCARDURB: return self->discard(client, arg);
      default:
        umockdev_ioctl_client_complete(client, -1, ENOTTY);
        return TRUE;
    }
  }
};

EmulatedScanner::EmulatedScanner(std::vector<std::pair<std::uint64_t, std::vector<std::uint8_t>>> scans, InjectedFault fault,
                                 bridge::SenderOptions sender, std::uint64_t group, std::string group_name)
    : impl_(std::make_unique<Impl>(fault, sender)) {
  for (auto& [id, payload] : scans) impl_->sender.enqueue(id, bridge::PayloadFormat::kGlb, std::move(payload), group);
  if (group != 0) impl_->sender.end_group(group, std::move(group_name));
  impl_->testbed = umockdev_testbed_new();
  impl_->handler = umockdev_ioctl_base_new();
  g_signal_connect(impl_->handler, "handle-ioctl", G_CALLBACK(Impl::on_ioctl), impl_.get());
  umockdev_testbed_attach_ioctl(impl_->testbed, "/dev/bus/usb/001/001", impl_->handler, nullptr);
  const std::string record = "P: /devices/usb1\nN: bus/usb/001/001\nE: SUBSYSTEM=usb\nE: DRIVER=usb\nE: BUSNUM=001\n"
                             "E: DEVNUM=001\nE: DEVNAME=/dev/bus/usb/001/001\nE: DEVTYPE=usb_device\n"
                             "A: bConfigurationValue=1\\n\nA: busnum=1\\n\nA: devnum=1\\n\nA: speed=480\\n\n"
                             "H: descriptors=" + descriptor_hex() + "\n";
  umockdev_testbed_add_from_string(impl_->testbed, record.c_str(), nullptr);
}

EmulatedScanner::~EmulatedScanner() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    for (auto* list : {&impl_->pending_in, &impl_->stuck_out, &impl_->reapable}) {
      for (UMockdevIoctlData* d : *list) g_object_unref(d);
      list->clear();
    }
  }
  g_clear_object(&impl_->handler);
  g_clear_object(&impl_->testbed);
}

void EmulatedScanner::tick() {
  bool remove = false, add = false;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    remove = std::exchange(impl_->remove_due, false);
    if (!impl_->firmware.plugged && impl_->fault.replug_after_ms >= 0 && Clock::now() >= impl_->replug_at) {
      impl_->firmware.plugged = true;
      impl_->fault.replug_after_ms = -1;
      add = true;
    }
  }
  if (remove) umockdev_testbed_uevent(impl_->testbed, "/sys/devices/usb1", "remove");
  if (add) umockdev_testbed_uevent(impl_->testbed, "/sys/devices/usb1", "add");
}

bridge::ScanOutcome EmulatedScanner::outcome(std::uint64_t scan_id) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->sender.outcome(scan_id);
}

bridge::ScanOutcome EmulatedScanner::group_outcome(std::uint64_t group) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->sender.group_outcome(group);
}

bool EmulatedScanner::firmware_idle() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->sender.idle();
}

bool EmulatedScanner::fault_fired() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->fired;
}

bool EmulatedScanner::plugged() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->firmware.plugged;
}

}  // namespace turnstyle::testing
