#include "turnstyle/bridge/bridge.h"

#include <libusb.h>

namespace turnstyle::bridge {

std::string usb_backend_version() {
  const libusb_version* v = libusb_get_version();
  return "libusb-1.0 " + std::to_string(v->major) + "." + std::to_string(v->minor) + "." + std::to_string(v->micro);
}

}  // namespace turnstyle::bridge
