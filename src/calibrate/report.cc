#include "df3d/calibrate/report.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "df3d/util/atomic_file.h"
#include "df3d/util/version.h"

namespace df3d {
namespace {

using nlohmann::ordered_json;

// JSON has no NaN: unknown values are null.
ordered_json Number(double value) {
  return std::isfinite(value) ? ordered_json(value) : ordered_json(nullptr);
}

ordered_json Stats(const ReprojectionStats& stats) {
  return {{"mean_px", Number(stats.overall_mean_px)},
          {"median_px", Number(stats.overall_median_px)},
          {"rmse_px", Number(stats.overall_rmse_px)},
          {"detections", stats.total}};
}

}  // namespace

std::string FormatCalibrationReport(const CalibrationResult& result, const CalibrationReportInputs& inputs) {
  ordered_json report;
  report["df3d_version"] = std::string(Version());
  report["inputs"] = {{"points2d", inputs.points2d}, {"initial", inputs.initial}, {"output", inputs.output}};
  report["parameters"] = inputs.parameters;
  report["detections"] = result.detections;
  report["points"] = result.tracks;
  report["epipolar_outliers"] = result.epipolar_outliers;
  report["trusted"] = result.trusted;
  report["reprojection"] = {
      {"note",
       "before/after: linear triangulation of every detection; trusted: consensus triangulation of the "
       "detections the final cameras trust"},
      {"before", Stats(result.before)},
      {"after", Stats(result.after)},
      {"trusted_after", Stats(result.trusted_after)}};
  ordered_json cameras = ordered_json::array();
  for (const auto& c : result.per_camera) {
    cameras.push_back({{"id", c.id},
                       {"adjusted", c.adjusted},
                       {"detections", c.detections},
                       {"trusted", c.trusted},
                       {"mean_before_px", Number(c.mean_before_px)},
                       {"mean_after_px", Number(c.mean_after_px)},
                       {"trusted_mean_after_px", Number(c.trusted_mean_after_px)}});
  }
  report["cameras"] = cameras;
  ordered_json rounds = ordered_json::array();
  for (const auto& r : result.rounds) {
    rounds.push_back({{"huber_px", r.huber_px},
                      {"outlier_px", r.outlier_px},
                      {"trusted", r.trusted},
                      {"residuals", r.adjustment.residuals},
                      {"points", r.adjustment.points},
                      {"reference_camera", result.cameras.cameras.at(r.adjustment.reference_camera).id},
                      {"iterations", r.adjustment.iterations},
                      {"initial_cost", r.adjustment.initial_cost},
                      {"final_cost", r.adjustment.final_cost},
                      {"termination", r.adjustment.termination},
                      {"seconds", r.adjustment.seconds}});
  }
  report["rounds"] = rounds;
  report["warnings"] = result.warnings;
  report["seconds"] = result.seconds;
  return report.dump(2) + "\n";
}

void WriteCalibrationReport(const std::filesystem::path& path, const CalibrationResult& result,
                            const CalibrationReportInputs& inputs) {
  WriteTextFileAtomically(path, FormatCalibrationReport(result, inputs));
}

}  // namespace df3d
