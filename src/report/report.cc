#include "df3d/report/report.h"

#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "df3d/embed/joint_angles.h"
#include "df3d/io/angles.h"
#include "df3d/io/calibration.h"
#include "df3d/io/csv.h"
#include "df3d/io/experiment.h"
#include "df3d/io/manifest.h"
#include "df3d/io/points2d.h"
#include "df3d/io/points3d.h"
#include "df3d/report/figures.h"
#include "df3d/report/html.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/version.h"
#include "video.h"

namespace df3d::report {
namespace fs = std::filesystem;

namespace {

ReportInputs WithDefaults(ReportInputs inputs, const fs::path& experiment) {
  const fs::path dir = experiment / "df3d";
  if (inputs.points3d.empty()) inputs.points3d = dir / "pose3d" / "points3d.csv";
  if (inputs.points2d.empty()) inputs.points2d = dir / "pose3d" / "points2d_corrected.csv";
  if (inputs.flagged.empty()) inputs.flagged = dir / "pose3d" / "flagged_frames.csv";
  if (inputs.calibration.empty()) inputs.calibration = dir / "calibration" / "calibration.toml";
  if (inputs.angles.empty()) inputs.angles = dir / "angles" / "angles.csv";
  return inputs;
}

void Require(const fs::path& path, const char* what) {
  if (!fs::exists(path)) ThrowInputError("{}: no such file ({})", path.string(), what);
}

struct Flagged {
  int frame = 0;
  std::string cameras, joints;
};

std::vector<Flagged> ReadFlagged(const fs::path& path) {
  std::vector<Flagged> flagged;
  if (!fs::exists(path)) return flagged;
  CsvReader csv(path);
  const int frame = csv.RequireColumn("frame"), cameras = csv.RequireColumn("cameras"),
            joints = csv.RequireColumn("joints");
  while (csv.Next()) {
    flagged.push_back(
        {static_cast<int>(csv.Int(frame)), std::string(csv.Field(cameras)), std::string(csv.Field(joints))});
  }
  return flagged;
}

// Per frame, per camera (rig order), per joint: the detection's pixel, NaN where there is none.
class PosesByFrame {
 public:
  PosesByFrame(const std::vector<Detection2D>& detections, const std::vector<Camera>& cameras, int joints)
      : cameras_(static_cast<int>(cameras.size())), joints_(joints) {
    std::map<int, int> column;
    for (int c = 0; c < cameras_; ++c) column[cameras[c].id] = c;
    for (const Detection2D& d : detections) {
      const auto c = column.find(d.camera);
      if (c == column.end() || d.joint < 0 || d.joint >= joints) continue;
      auto& frame = frames_[d.frame];
      if (frame.empty()) frame.assign(cameras_, Unknown());
      frame[c->second][d.joint] = {d.x, d.y};
    }
  }
  std::vector<std::vector<Eigen::Vector2d>> At(int frame) const {
    const auto it = frames_.find(frame);
    return it == frames_.end() ? std::vector<std::vector<Eigen::Vector2d>>(cameras_, Unknown()) : it->second;
  }

 private:
  std::vector<Eigen::Vector2d> Unknown() const {
    return std::vector<Eigen::Vector2d>(joints_, Eigen::Vector2d::Constant(std::nan("")));
  }
  int cameras_, joints_;
  std::map<int, std::vector<std::vector<Eigen::Vector2d>>> frames_;
};

std::string Png(const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw InternalError("PNG encoding failed");
  return {bytes.begin(), bytes.end()};
}

std::string Format(double value, const char* unit = "") {
  return std::isfinite(value) ? fmt::format("{:.2f}{}", value, unit) : "-";
}

}  // namespace

std::vector<std::string> ReportInputPaths(const ReportInputs& given, const fs::path& experiment) {
  const ReportInputs inputs = WithDefaults(given, experiment);
  std::vector<std::string> paths;
  for (const fs::path& p :
       {inputs.points3d, inputs.points2d, inputs.flagged, inputs.calibration, inputs.angles}) {
    paths.push_back(ExperimentPath(p, experiment));
  }
  paths.push_back("images");
  return paths;
}

ReportSummary WriteReport(const fs::path& experiment, const RigSetup& setup, const ReportInputs& given,
                          const ReportOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const ReportInputs inputs = WithDefaults(given, experiment);
  Require(inputs.points3d, "the 3D pose: run `df3d correct` first");
  Require(inputs.points2d, "the corrected 2D detections: run `df3d correct` first");
  Require(inputs.calibration, "the calibration: run `df3d calibrate` first");
  const Skeleton& skeleton = setup.skeleton;
  const double fps = setup.rig.fps;

  const Points3D points = ReadPoints3D(inputs.points3d, skeleton);
  if (points.num_frames() == 0) ThrowInputError("{}: no frames", inputs.points3d.string());
  Points2DReadOptions read;
  read.rig = &setup.rig;
  const std::vector<Detection2D> detections = ReadPoints2D(inputs.points2d, skeleton, read);
  const std::vector<Camera> cameras =
      InRigOrder(ReadCalibration(inputs.calibration), setup.rig, inputs.calibration.string()).cameras;
  const std::vector<Flagged> flagged = ReadFlagged(inputs.flagged);
  const int joints = skeleton.num_joints();

  ReportSummary summary;
  summary.directory = experiment / "df3d" / "report";
  summary.frames = points.num_frames();
  summary.flagged = static_cast<int>(flagged.size());
  const Reprojection reprojection = ComputeReprojection(points, detections, cameras, joints);
  summary.reprojection_mean_px = reprojection.mean_px;
  summary.reprojection_median_px = reprojection.median_px;

  int row = points.num_frames() / 2;
  if (options.frame >= 0) {
    const auto it = std::find(points.fnum.begin(), points.fnum.end(), options.frame);
    if (it == points.fnum.end()) {
      ThrowInputError("report.frame = {}: {} has frames {}..{}", options.frame, inputs.points3d.string(),
                      points.fnum.front(), points.fnum.back());
    }
    row = static_cast<int>(it - points.fnum.begin());
  }
  const int frame = points.fnum[row];

  std::optional<Experiment> recording;
  try {
    DiscoverOptions discover;
    discover.check_every_image = false;
    recording = DiscoverExperiment(experiment, setup.rig, discover);
  } catch (const InputError& error) {
    // Without the folder's path, so that the same results read the same wherever they are.
    summary.notes.push_back(
        fs::exists(experiment / "images")
            ? fmt::format("the camera images cannot be read ({}): no detections figure, no 2D video",
                          error.what())
            : "no images/ folder: no detections figure, no 2D video");
  }
  std::optional<BodyFrame> body;
  try {
    body = ComputeBodyFrame(points, skeleton);
  } catch (const InputError& error) {
    summary.notes.push_back(fmt::format("{}: no 3D views, no 3D video", error.what()));
  }

  AtomicDirectory out(summary.directory);
  const fs::path dir = out.temporary_path();
  HtmlPage page;
  const auto add_figure = [&](const std::string& file, const cv::Mat& image, const std::string& title,
                              const std::string& caption) {
    const std::string png = Png(image);
    std::ofstream(dir / file, std::ios::binary).write(png.data(), static_cast<std::streamsize>(png.size()));
    summary.files.push_back(file);
    page.figures.push_back({title, caption, png, file});
  };

  PosesByFrame poses(detections, cameras, joints);
  std::vector<int> ids;
  for (const Camera& c : cameras) ids.push_back(c.id);
  if (recording) {
    FrameReader reader(*recording);
    std::vector<cv::Mat> images;
    for (int c = 0; c < static_cast<int>(cameras.size()); ++c) images.push_back(reader.Read(c, frame));
    add_figure("detections.png",
               DetectionsFigure(images, poses.At(frame), ids, skeleton, options.image_scale,
                                fmt::format("frame {} ({:.2f} s)", frame, frame / fps)),
               fmt::format("Corrected detections, frame {}", frame),
               "the corrected 2D pose of every camera, the skeleton's bones coloured by limb");
  }
  if (body) {
    const SkeletonViews views(points, *body, skeleton);
    add_figure("skeleton3d.png", views.Draw(row, fmt::format("frame {}", frame)), "3D pose",
               "the corrected 3D pose of the same frame in the fly's body frame (x front, y right, z up)");
  }
  add_figure(
      "reprojection.png", ReprojectionFigure(reprojection, skeleton, cameras),
      "Reprojection error per camera and joint",
      fmt::format("distance from each corrected detection to the projection of the corrected 3D point; "
                  "{} detections, 95% within {:.1f} px",
                  reprojection.detections, reprojection.p95_px));
  if (fs::exists(inputs.angles)) {
    add_figure("angles.png", AnglesFigure(ReadAngles(inputs.angles), fps), "Joint angles",
               "the 34 angles of `df3d angles`, per leg and for the head and abdomen");
  } else {
    summary.notes.push_back(inputs.angles.string() +
                            " is missing (run `df3d angles`): no joint-angle traces");
  }
  std::vector<int> flagged_frames;
  for (const Flagged& f : flagged) flagged_frames.push_back(f.frame);
  add_figure("flagged.png", FlaggedFigure(flagged_frames, points.fnum.front(), points.num_frames(), fps),
             "Flagged frames",
             "frames to check or annotate: views without a heatmap candidate near the pose");

  const int video_rows =
      options.video_frames > 0 ? std::min(options.video_frames, points.num_frames()) : points.num_frames();
  if (options.videos && recording) {
    FrameReader reader(*recording);
    std::optional<Mp4Writer> writer;
    ProgressBar progress("report: video_2d.mp4", static_cast<std::size_t>(video_rows), options.progress);
    for (int r = 0; r < video_rows; ++r) {
      const int f = points.fnum[r];
      std::vector<cv::Mat> images;
      for (int c = 0; c < static_cast<int>(cameras.size()); ++c) images.push_back(reader.Read(c, f));
      cv::Mat tile = DetectionsFigure(images, poses.At(f), ids, skeleton, options.image_scale,
                                      fmt::format("frame {} ({:.2f} s)", f, f / fps));
      if (!writer) writer.emplace(dir / "video_2d.mp4", fps, cv::Size(tile.cols & ~1, tile.rows & ~1));
      writer->Write(tile);
      progress.Advance();
    }
    if (writer) {
      writer->Close();
      summary.files.push_back("video_2d.mp4");
      page.videos.push_back("video_2d.mp4");
    }
  }
  if (options.videos && body) {
    const SkeletonViews views(points, *body, skeleton);
    std::optional<Mp4Writer> writer;
    for (int r = 0; r < video_rows; ++r) {
      const cv::Mat image =
          views.Draw(r, fmt::format("frame {} ({:.2f} s)", points.fnum[r], points.fnum[r] / fps));
      if (!writer) writer.emplace(dir / "video_3d.mp4", fps, cv::Size(image.cols & ~1, image.rows & ~1));
      writer->Write(image);
    }
    if (writer) {
      writer->Close();
      summary.files.push_back("video_3d.mp4");
      page.videos.push_back("video_3d.mp4");
    }
  }

  // summary.json: the figures in numbers, for scripts and `df3d run`'s table.
  nlohmann::json cameras_json = nlohmann::json::array();
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const double v = reprojection.camera_mean_px[static_cast<Eigen::Index>(c)];
    cameras_json.push_back(
        {{"id", cameras[c].id}, {"mean_px", std::isfinite(v) ? nlohmann::json(v) : nullptr}});
  }
  nlohmann::json joints_json = nlohmann::json::object();
  for (int j = 0; j < joints; ++j) {
    const double v = reprojection.joint_mean_px[j];
    joints_json[skeleton.joint_name(j)] = std::isfinite(v) ? nlohmann::json(v) : nullptr;
  }
  const auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  const nlohmann::json summary_json = {{"df3d_version", Version()},
                                       {"frames", summary.frames},
                                       {"frame_shown", frame},
                                       {"flagged_frames", summary.flagged},
                                       {"reprojection",
                                        {{"mean_px", number(reprojection.mean_px)},
                                         {"median_px", number(reprojection.median_px)},
                                         {"p95_px", number(reprojection.p95_px)},
                                         {"detections", reprojection.detections},
                                         {"cameras", cameras_json},
                                         {"joints", joints_json}}},
                                       {"files", summary.files},
                                       {"notes", summary.notes}};
  WriteTextFileAtomically(dir / "summary.json", summary_json.dump(2) + "\n");

  page.title = "df3d report: " + experiment.filename().string();
  page.subtitle = fmt::format("{} — df3d {}, {}", fs::absolute(experiment).lexically_normal().string(),
                              Version(), UtcTimestamp());
  page.facts = {{"frames", fmt::format("{} ({:.2f} s at {} fps)", summary.frames, summary.frames / fps, fps)},
                {"cameras", std::to_string(cameras.size())},
                {"reprojection error",
                 fmt::format("mean {} px, median {} px, 95% within {} px", Format(reprojection.mean_px),
                             Format(reprojection.median_px), Format(reprojection.p95_px))},
                {"flagged frames", std::to_string(summary.flagged)}};
  page.notes = summary.notes;
  HtmlTable stages{"Stages", {"stage", "finished", "seconds", "df3d"}, {}};
  const Manifest manifest = Manifest::Load(experiment / "df3d" / "manifest.json");
  for (const auto& [name, record] : manifest.stages()) {
    stages.rows.push_back(
        {name, record.finished_at, fmt::format("{:.1f}", record.seconds), record.df3d_version});
  }
  page.tables.push_back(stages);
  HtmlTable flagged_table{
      fmt::format("Flagged frames ({})", flagged.size()), {"frame", "cameras", "joints"}, {}};
  for (std::size_t i = 0; i < flagged.size() && i < 200; ++i) {
    flagged_table.rows.push_back({std::to_string(flagged[i].frame), flagged[i].cameras, flagged[i].joints});
  }
  if (flagged.size() > 200)
    flagged_table.rows.push_back({"...", fmt::format("{} more", flagged.size() - 200), ""});
  page.tables.push_back(flagged_table);
  WriteTextFileAtomically(dir / "index.html", RenderHtml(page));
  summary.files.push_back("summary.json");
  summary.files.push_back("index.html");
  out.Commit();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace df3d::report
