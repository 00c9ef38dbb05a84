#include "df3d/synth/synth.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <ctime>
#include <functional>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "df3d/io/calibration.h"
#include "df3d/io/config_files.h"
#include "df3d/io/manifest.h"
#include "df3d/io/npy.h"
#include "df3d/io/points3d.h"
#include "df3d/synth/behaviour.h"
#include "df3d/synth/recording.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/parallel.h"
#include "df3d/util/progress.h"
#include "df3d/util/version.h"

namespace df3d::synth {
namespace fs = std::filesystem;
namespace {

// How far in front of a joint a surface may be and the joint still count as seen: the limb's
// own surface is one radius in front of its axis.
constexpr double kVisibilityToleranceMm = 0.18;

std::uint64_t FrameSeed(std::uint64_t seed, int frame, int camera) {
  return seed * 1000003ULL + static_cast<std::uint64_t>(frame) * 131ULL + static_cast<std::uint64_t>(camera);
}

void CheckOptions(const SynthOptions& o) {
  if (o.out.empty()) ThrowInputError("synth: --out is required");
  if (o.frames == 0 || o.frames < -1) ThrowInputError("synth: --frames must be positive, not {}", o.frames);
  if (o.behaviour != "trial" && !ParseBehaviour(o.behaviour)) {
    ThrowInputError("synth: unknown behaviour '{}' (expected forward, backward, groom, rest or trial)",
                    o.behaviour);
  }
  if (o.detections != "none" && o.detections != "noisy" && o.detections != "candidates") {
    ThrowInputError("synth: unknown --detections '{}' (expected none, noisy or candidates)", o.detections);
  }
  if (o.video && !o.images) ThrowInputError("synth: --video and --no-images exclude each other");
  std::error_code ec;
  if (fs::exists(o.out, ec) && !fs::is_empty(o.out, ec) && !o.force) {
    ThrowInputError("{} exists and is not empty (remove it or pass --force to replace it)", o.out.string());
  }
}

void WriteTruth2D(const fs::path& path, const Truth2D& truth, const Rig& rig, const Skeleton& skeleton) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "frame,camera,joint,x,y,score,visible\n";
    for (int f = 0; f < truth.frames; ++f) {
      for (int c = 0; c < truth.cameras; ++c) {
        for (int j = 0; j < truth.joints; ++j) {
          const std::size_t i = truth.Index(f, c, j);
          out << f << ',' << rig.cameras[c].id << ',' << skeleton.joint_name(j) << ','
              << fmt::format("{}", truth.pixel[i].x()) << ',' << fmt::format("{}", truth.pixel[i].y())
              << ",1," << int{truth.visible[i]} << '\n';
        }
      }
    }
  });
}

void WriteBehaviour(const fs::path& path, const std::vector<FrameLabel>& labels) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "frame,behaviour,stimulation\n";
    for (std::size_t f = 0; f < labels.size(); ++f) {
      out << f << ',' << BehaviourName(labels[f].behaviour) << ',' << int{labels[f].stimulation} << '\n';
    }
  });
}

}  // namespace

SynthSummary RunSynth(const SynthOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  CheckOptions(options);
  const RigSetup setup = LoadRigSetup(options.rig);
  const Rig& rig = setup.rig;
  const Skeleton& skeleton = setup.skeleton;
  const BodyFrame body = AnimalFrame(rig);
  const FlyModel fly(options.seed);

  std::vector<Bout> bouts;
  if (options.behaviour == "trial") {
    bouts = PlanTrial(options.genotype, options.frames, rig.fps, options.seed);
  } else {
    bouts = PlanBehaviour(*ParseBehaviour(options.behaviour), options.frames < 0 ? 100 : options.frames,
                          rig.fps, options.seed);
  }
  const std::vector<FlyPose> poses = PosesOnBall(fly, bouts, rig.fps, options.seed);
  const int frames = static_cast<int>(poses.size());
  const int cameras = rig.num_cameras();
  const CameraGroup truth_cameras = TrueCameras(rig, options.seed);
  const CameraGroup rough_cameras = RoughCameras(rig, truth_cameras, options.seed);

  const auto keypoints = WorldKeypoints(fly, body, poses, skeleton);

  AtomicDirectory output(options.out);
  const fs::path dir = output.temporary_path();
  if (options.images) fs::create_directories(dir / "images");
  fs::create_directories(dir / "truth");

  Truth2D truth{frames, cameras, skeleton.num_joints(), {}, {}};
  truth.pixel.resize(static_cast<std::size_t>(frames) * cameras * truth.joints);
  truth.visible.assign(truth.pixel.size(), 0);

  // Render every view (or, without images, depth-test the joints' pixels only). Images and
  // truth alone: runs of one camera's frames in parallel; videos: one camera per thread, frames
  // in order.
  ProgressBar progress("synth", static_cast<std::size_t>(frames) * cameras);
  const Scene still = MakeScene(fly.Geometry(StandingPose()), fly, body);
  std::vector<CameraRenderer> renderers;
  for (const Camera& camera : truth_cameras.cameras) renderers.emplace_back(camera, still, options.render);
  // Work images, reused from one render to the next (fresh ones would cost a page fault per 4 kB).
  std::mutex pool_mutex;
  std::vector<std::unique_ptr<RenderBuffers>> pool;
  const auto acquire = [&] {
    std::lock_guard lock(pool_mutex);
    if (pool.empty()) return std::make_unique<RenderBuffers>();
    auto buffers = std::move(pool.back());
    pool.pop_back();
    return buffers;
  };
  const auto release = [&](std::unique_ptr<RenderBuffers> buffers) {
    std::lock_guard lock(pool_mutex);
    pool.push_back(std::move(buffers));
  };
  const auto scene_of = [&](int f) { return MakeScene(fly.Geometry(poses[f]), fly, body); };
  // Records the truth of view (f, c) of `scene` (frame f's) without drawing it: the depth at the
  // joints' pixels only, which gives the same visibility as a render.
  const auto depth_test = [&](int f, int c, const Scene& scene) {
    const Camera& camera = truth_cameras.cameras[c];
    std::vector<cv::Point> pixels;
    std::vector<int> joints;
    for (int j = 0; j < truth.joints; ++j) {
      truth.pixel[truth.Index(f, c, j)] = camera.Project(keypoints[f][j]);
      if (const auto pixel = VisibilityPixel(camera, keypoints[f][j])) {
        pixels.push_back(*pixel);
        joints.push_back(j);
      }
    }
    const std::vector<float> depth = renderers[c].DepthAt(scene.fly, pixels);
    for (std::size_t k = 0; k < joints.size(); ++k) {
      truth.visible[truth.Index(f, c, joints[k])] =
          IsVisible(camera, depth[k], keypoints[f][joints[k]], kVisibilityToleranceMm);
    }
    progress.Advance();
  };
  // Renders view (f, c) of `scene` in `buffers`, records the truth, and hands the image to `use`.
  const auto render = [&](int f, int c, const Scene& scene, RenderBuffers& buffers,
                          const std::function<void(const cv::Mat&)>& use) {
    const Camera& camera = truth_cameras.cameras[c];
    const View view = renderers[c].Render(scene.fly, FrameSeed(options.seed, f, c), &buffers);
    for (int j = 0; j < truth.joints; ++j) {
      const std::size_t i = truth.Index(f, c, j);
      truth.pixel[i] = camera.Project(keypoints[f][j]);
      truth.visible[i] = IsVisible(camera, view.depth, keypoints[f][j], kVisibilityToleranceMm);
    }
    use(view.image);
    progress.Advance();
  };
  int images_written = 0;
  std::mutex count_mutex;

  if (options.video) {
    ParallelFor(cameras, options.threads, [&](std::size_t c) {
      const fs::path file = dir / "images" / fmt::format("camera_{}.mp4", rig.cameras[c].id);
      cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), rig.fps,
                             cv::Size(rig.image_width, rig.image_height), false);
      if (!writer.isOpened()) ThrowInputError("cannot write video {}", file.string());
      auto buffers = acquire();
      for (int f = 0; f < frames; ++f) {
        render(f, static_cast<int>(c), scene_of(f), *buffers,
               [&](const cv::Mat& image) { writer.write(image); });
      }
      release(std::move(buffers));
      std::lock_guard lock(count_mutex);
      images_written += frames;
    });
  } else {
    // In runs of kRun frames of one camera, so that a run's renders, which share their work
    // images, restore only what the one before changed. A run's scenes are made once, by the
    // first of its cameras' tasks (which come one after another), and freed after the last.
    constexpr int kRun = 25;
    const int runs = (frames + kRun - 1) / kRun;
    struct RunScenes {
      std::once_flag made;
      std::vector<Scene> scenes;
      std::atomic<int> cameras_left;
    };
    std::vector<std::unique_ptr<RunScenes>> run_scenes;
    for (int run = 0; run < runs; ++run) {
      run_scenes.push_back(std::make_unique<RunScenes>());
      run_scenes.back()->cameras_left = cameras;
    }
    const std::vector<int> jpeg = {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality};
    ParallelFor(static_cast<std::size_t>(runs) * cameras, options.threads, [&](std::size_t k) {
      const int c = static_cast<int>(k % cameras), run = static_cast<int>(k / cameras), first = run * kRun;
      const int end = std::min(frames, first + kRun);
      RunScenes& shared = *run_scenes[run];
      std::call_once(shared.made, [&] {
        for (int f = first; f < end; ++f) shared.scenes.push_back(scene_of(f));
      });
      if (!options.images) {
        for (int f = first; f < end; ++f) depth_test(f, c, shared.scenes[f - first]);
      } else {
        auto buffers = acquire();
        for (int f = first; f < end; ++f) {
          render(f, c, shared.scenes[f - first], *buffers, [&](const cv::Mat& image) {
            const fs::path file = dir / "images" / fmt::format("camera_{}_img_{}.jpg", rig.cameras[c].id, f);
            if (!cv::imwrite(file.string(), image, jpeg)) ThrowInputError("cannot write {}", file.string());
            std::lock_guard lock(count_mutex);
            ++images_written;
          });
        }
        release(std::move(buffers));
      }
      if (--shared.cameras_left == 0) std::vector<Scene>().swap(shared.scenes);
    });
  }
  progress.Finish();

  Points3D points = Points3D::Unknown(frames, skeleton.num_joints());
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      int seen = 0;
      for (int c = 0; c < cameras; ++c) seen += truth.visible[truth.Index(f, c, j)];
      points.SetPosition(f, j, keypoints[f][j]);
      points.error(f, j) = 0.0;
      points.score(f, j) = 1.0;
      points.ncams(f, j) = seen;
    }
  }
  WritePoints3D(dir / "truth" / "points3d.csv", points, skeleton);
  WriteTruth2D(dir / "truth" / "points2d.csv", truth, rig, skeleton);
  WriteCalibration(dir / "truth" / "calibration.toml", truth_cameras);
  WriteBehaviour(dir / "truth" / "behaviour.csv", LabelFrames(bouts));
  WriteCalibration(dir / "calibration_rough.toml", rough_cameras);

  if (options.detections != "none") {
    const fs::path pose2d = dir / "df3d" / "pose2d";
    fs::create_directories(pose2d);
    StageRecord record;
    record.parameters["source"] = "\"df3d synth\"";
    record.parameters["detections"] = "\"" + options.detections + "\"";
    record.parameters["seed"] = std::to_string(options.seed);
    if (options.detections == "noisy") {
      WritePoints2D(pose2d / "points2d.csv",
                    NoisyDetections(truth, rig, skeleton, options.noisy, options.seed), skeleton);
    } else {
      const Candidates candidates = MakeCandidates(truth, rig, skeleton, options.candidates, options.seed);
      WriteNpy(pose2d / "candidates.npy", candidates.shape, candidates.values.data());
      WritePoints2D(pose2d / "points2d.csv", ArgmaxDetections(candidates, rig), skeleton);
      record.outputs.push_back("df3d/pose2d/candidates.npy");
    }
    record.outputs.push_back("df3d/pose2d/points2d.csv");
    if (options.images) record.inputs.push_back({"images", FingerprintInput(dir, "images")});
    record.df3d_version = Version();
    record.finished_at = UtcTimestamp();
    Manifest manifest;
    manifest.Record("pose2d", record);
    manifest.Save(dir / "df3d" / "manifest.json");
  }
  output.Commit();

  SynthSummary summary;
  summary.frames = frames;
  summary.cameras = cameras;
  summary.images_written = images_written;
  std::size_t visible = 0;
  for (const auto v : truth.visible) visible += v;
  summary.visible_fraction = static_cast<double>(visible) / static_cast<double>(truth.visible.size());
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  spdlog::info("synth: {} frames x {} cameras in {:.1f} s, {:.0f}% of joints visible", frames, cameras,
               summary.seconds, 100.0 * summary.visible_fraction);
  return summary;
}

}  // namespace df3d::synth
