#include "fftw_planner.h"

namespace df3d {

std::mutex& FftwPlannerMutex() {
  // One planner per process, so one lock per process.
  static std::mutex mutex;
  return mutex;
}

}  // namespace df3d
