#include "turnstyle/base/version.h"

namespace turnstyle {

const char* version_string() noexcept { return TURNSTYLE_VERSION_STRING; }

}  // namespace turnstyle
