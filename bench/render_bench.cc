// Where the synthetic renderer's time goes, per image: the fly drawn over the background (ray
// casting and shading, and the blur of the box it changed: a render less the render of an empty
// fly), of which the lenses' depth of field (a render less one with all in focus), the rest of a
// render (the render of an empty fly: the sensor's noise and 8-bit conversion), and JPEG encoding
// as `df3d synth` writes it. A frame's render restores what the frame before changed, as in
// `df3d synth`. One thread; each figure is the minimum over the rounds of the mean over the
// frames, so that a busy shared machine inflates it least.
//
//   df3d_render_bench [FRAMES [ROUNDS [SEED]]]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "df3d/io/config_files.h"
#include "df3d/synth/behaviour.h"
#include "df3d/synth/render.h"
#include "df3d/synth/scene.h"
#include "df3d/synth/synth.h"

namespace {

using namespace df3d;
using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

}  // namespace

int main(int argc, char** argv) {
  const int frames = std::max(1, argc > 1 ? std::atoi(argv[1]) : 40);
  const int rounds = std::max(1, argc > 2 ? std::atoi(argv[2]) : 5);
  const std::uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 5;
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const Rig& rig = setup.rig;
  const synth::BodyFrame body = synth::AnimalFrame(rig);
  const synth::FlyModel fly(seed);
  const std::vector<synth::FlyPose> poses = synth::GeneratePoses(
      synth::PlanBehaviour(synth::Behaviour::kForward, frames, rig.fps, seed), rig.fps, seed);
  const CameraGroup cameras = synth::TrueCameras(rig, seed);
  const synth::Scene still = synth::MakeScene(fly.Geometry(synth::StandingPose()), fly, body);
  std::vector<synth::Scene> scenes;
  for (const synth::FlyPose& pose : poses) scenes.push_back(synth::MakeScene(fly.Geometry(pose), fly, body));

  std::printf("%-8s %12s %12s %12s %12s %12s\n", "camera", "fly ms", "defocus ms", "rest ms", "jpeg ms",
              "total ms");
  const std::vector<int> jpeg = {cv::IMWRITE_JPEG_QUALITY, synth::SynthOptions{}.jpeg_quality};
  double sum_total = 0.0;
  for (const Camera& camera : cameras.cameras) {
    synth::CameraRenderer renderer(camera, still, {});
    synth::RenderOptions in_focus;
    in_focus.defocus_px_per_unit = 0.0;
    const synth::CameraRenderer flat(camera, still, in_focus);
    const synth::FlyGeometry nothing;
    // Each renderer its own buffers, as `df3d synth` renders a camera's frames in a row: a
    // render restores what the one before it changed.
    synth::RenderBuffers buffers, empty_buffers, flat_buffers;
    std::vector<uchar> encoded;
    double best_empty = std::numeric_limits<double>::infinity(), best_all = best_empty,
           best_jpeg = best_empty, best_flat = best_empty;
    for (int r = 0; r < rounds; ++r) {
      Clock::duration empty_time{}, all_time{}, jpeg_time{}, flat_time{};
      for (int f = 0; f < frames; ++f) {
        const auto t0 = Clock::now();
        renderer.Render(nothing, f, &empty_buffers);
        const auto t1 = Clock::now();
        const synth::View view = renderer.Render(scenes[f].fly, f, &buffers);
        const auto t2 = Clock::now();
        cv::imencode(".jpg", view.image, encoded, jpeg);
        const auto t3 = Clock::now();
        flat.Render(scenes[f].fly, f, &flat_buffers);
        flat_time += Clock::now() - t3;
        empty_time += t1 - t0;
        all_time += t2 - t1;
        jpeg_time += t3 - t2;
      }
      best_empty = std::min(best_empty, Ms(empty_time) / frames);
      best_all = std::min(best_all, Ms(all_time) / frames);
      best_jpeg = std::min(best_jpeg, Ms(jpeg_time) / frames);
      best_flat = std::min(best_flat, Ms(flat_time) / frames);
    }
    const double fly_ms = std::max(0.0, best_all - best_empty);
    std::printf("%-8d %12.2f %12.2f %12.2f %12.2f %12.2f\n", camera.id, fly_ms,
                std::max(0.0, best_all - best_flat), best_empty, best_jpeg, best_all + best_jpeg);
    sum_total += best_all + best_jpeg;
  }
  const double per_image = sum_total / static_cast<double>(cameras.cameras.size());
  std::printf("mean %.2f ms per image on one thread: a 900-frame trial of 7 cameras is %.1f s of one core\n",
              per_image, per_image * 900 * 7 / 1000.0);
  return 0;
}
