// report.json of the calibration stage: per camera the reprojection errors before and after and
// the trusted detections, each round's solver summary, the outlier counts and the inputs.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "df3d/calibrate/calibrate.h"

namespace df3d {

struct CalibrationReportInputs {
  std::string points2d;                           // the detections' file
  std::string initial;                            // the initial calibration's file, or the rig it came from
  std::string output;                             // the calibration written
  std::map<std::string, std::string> parameters;  // the effective options, key -> value text
};

std::string FormatCalibrationReport(const CalibrationResult& result, const CalibrationReportInputs& inputs);
// Writes atomically.
void WriteCalibrationReport(const std::filesystem::path& path, const CalibrationResult& result,
                            const CalibrationReportInputs& inputs);

}  // namespace df3d
