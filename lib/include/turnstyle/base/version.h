// Library version.
#pragma once

namespace turnstyle {

/// "MAJOR.MINOR.PATCH" of the library that was linked.
const char* version_string() noexcept;

}  // namespace turnstyle
