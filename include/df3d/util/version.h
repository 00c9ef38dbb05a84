#pragma once

namespace df3d {

// df3d's version, "MAJOR.MINOR.PATCH", from CMakeLists.txt.
const char* Version();

}  // namespace df3d
