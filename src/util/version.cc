#include "df3d/util/version.h"

namespace df3d {

const char* Version() { return DF3D_VERSION; }

}  // namespace df3d
