// FFTW's planner is not thread-safe: every plan in df3d is made and destroyed under this lock.
// Executing a plan (fftw_execute_dft*) on new arrays is thread-safe and needs no lock.
#pragma once

#include <mutex>

namespace df3d {

std::mutex& FftwPlannerMutex();

}  // namespace df3d
