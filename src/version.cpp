#include "fpps/version.h"

namespace fpps {
const char* version() {
  return FPPS_VERSION;
}
}  // namespace fpps
