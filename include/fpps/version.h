#pragma once
// fpps's version, the project's (CMakeLists.txt's project() line): what
// `fpps --version`, fpps.__version__ and the wheel's metadata say.

namespace fpps {
const char* version();
}  // namespace fpps
