// turnstyle::bridge — the scanner link. Until the wire protocol lands (see the bridge issue)
// this module only reports the USB backend it was built against.
#pragma once

#include <string>

namespace turnstyle::bridge {

/// "libusb-1.0 MAJOR.MINOR.MICRO" of the linked libusb.
std::string usb_backend_version();

}  // namespace turnstyle::bridge
