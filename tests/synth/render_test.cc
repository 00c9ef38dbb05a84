// The renderer's look, on scenes made in the test: the holder, the outlines of the body's parts
// and the legs' segments, each rendered alone or side by side with a variant.
#include "df3d/synth/render.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>
#include <vector>

#include "df3d/io/config_files.h"
#include "df3d/synth/behaviour.h"
#include "df3d/synth/fly.h"
#include "df3d/synth/scene.h"

namespace df3d::synth {
namespace {

const RigSetup& Fly() {
  static const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  return setup;
}

// Without blur, defocus or noise.
constexpr RenderOptions kSharp{.blur_sigma_px = 0.0, .noise = {.amount = 0.0}, .defocus_px_per_unit = 0.0};

// The row where the holder ends at a column: the first from the top that is black (to the
// oblique and front cameras, where the holder shines).
int HolderEdgeRow(const cv::Mat& image, int column) {
  for (int y = 0; y < image.rows; ++y)
    if (image.at<unsigned char>(y, column) < 25) return y;
  return image.rows;
}
// The same from the holder's geometry (to the side cameras the holder is nearly black): the
// first row wholly below its edge.
int HolderEdgeRow(const CameraRenderer& renderer, int column) {
  return static_cast<int>(std::ceil(renderer.Holder().edge.at(column)));
}
// And the first past the bright line along the edge.
int FirstRowBelowHolder(const CameraRenderer& renderer, int column) {
  return HolderEdgeRow(renderer, column) + 2;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(SynthHolder, ItsEdgePassesOverTheThoraxAndTiltsWithTheFlysMount) {
  // The background alone (holder and ball) in camera 0, which sees the fly obliquely and to
  // which the holder shines, for flies mounted differently (seeds), the cameras the same.
  const Rig& rig = Fly().rig;
  const BodyFrame body = AnimalFrame(rig);
  const Camera camera = TrueCameras(rig, 1).cameras[0];
  std::vector<int> tilts;
  for (const std::uint64_t seed : {1, 2, 3, 4, 5, 6}) {
    const FlyModel fly(seed);
    const Scene scene = MakeScene(FlyGeometry{}, fly, body);
    RenderBuffers buffers;
    const cv::Mat image = CameraRenderer(camera, scene, RenderOptions{}).Render(scene.fly, 0, &buffers).image;
    // Over the thorax, where the fly hangs from it.
    const Eigen::Vector2d over = camera.Project(scene.holder_edge);
    EXPECT_NEAR(HolderEdgeRow(image, static_cast<int>(over.x())), over.y(), 3.0) << "seed " << seed;
    // A few degrees from level, across the image.
    const int tilt = HolderEdgeRow(image, 20) - HolderEdgeRow(image, image.cols - 21);
    EXPECT_LT(std::abs(tilt), 120) << "seed " << seed;
    tilts.push_back(tilt);
  }
  const auto [low, high] = std::minmax_element(tilts.begin(), tilts.end());
  EXPECT_GT(*high - *low, 15) << "no two flies are mounted alike";
}

TEST(SynthHolder, ToTheSideCamerasItComesDownAheadOfTheFaceAndClimbsBehindTheAbdomen) {
  // The sample's side cameras see the holder's lower edge as an arch: in camera 1, 61-125 over
  // the abdomen, ~120 over the thorax, 204 just ahead of the face (a dim grey part of the holder,
  // 20-55, comes down there) and 146 at the image's edge; the oblique cameras see no such arch.
  // The background alone, for flies mounted differently (seeds): here the edge comes down by
  // 80-108 px 0.2 units ahead of the face and climbs by 33-70 px 3 units behind the thorax in
  // cameras 1 and 5, the part that comes down grey 25-35; cameras 0 and 6 within 25 px (the
  // mount's tilt).
  const Rig& rig = Fly().rig;
  const CameraGroup cameras = TrueCameras(rig, 1);
  RenderBuffers buffers;
  for (const std::uint64_t seed : {1, 2, 3, 4}) {
    const FlyModel fly(seed);
    const Scene scene = MakeScene(FlyGeometry{}, fly, AnimalFrame(rig));
    const Eigen::Vector3d ahead = scene.holder_edge + (fly.holder().face + 0.2) * scene.forward;
    const Eigen::Vector3d behind = scene.holder_edge - 3.0 * scene.forward;
    for (const int c : {0, 1, 5, 6}) {
      const Camera& camera = cameras.cameras[c];
      const CameraRenderer renderer(camera, scene, kSharp);
      const std::vector<double>& edge = renderer.Holder().edge;
      const auto row = [&](const Eigen::Vector3d& p) {
        return edge.at(std::clamp(static_cast<int>(camera.Project(p).x()), 0, camera.width - 1));
      };
      const double over = row(scene.holder_edge), down = row(ahead) - over, up = over - row(behind);
      if (c == 1 || c == 5) {
        EXPECT_GT(down, 60.0) << "seed " << seed << ", camera " << c;
        EXPECT_GT(up, 25.0) << "seed " << seed << ", camera " << c;
        // The part that comes down is grey, not black, and ends in black.
        const cv::Mat image = renderer.Render(scene.fly, 0, &buffers).image;
        const int x = static_cast<int>(camera.Project(ahead).x());
        const int rim = static_cast<int>(row(ahead));
        const cv::Scalar part =
            cv::mean(image(cv::Rect(x - 10, static_cast<int>(over), 20, rim - 25 - static_cast<int>(over))));
        const cv::Scalar below = cv::mean(image(cv::Rect(x - 10, rim + 5, 20, 20)));
        EXPECT_GT(part[0], 12.0) << "seed " << seed << ", camera " << c;
        EXPECT_LT(below[0], 3.0) << "seed " << seed << ", camera " << c;
      } else {
        EXPECT_LT(std::abs(down), 30.0) << "seed " << seed << ", camera " << c;
        EXPECT_LT(std::abs(up), 30.0) << "seed " << seed << ", camera " << c;
      }
    }
  }
}

TEST(SynthHolder, SeenFromTheFrontEndsInAThinBrightLine) {
  // The sample's front camera (3) sees the holder even, grey 95 with a spread of 5 over its top
  // rows, ending in a thin bright line along its edge; the oblique cameras see the lights' broad
  // highlights above the edge instead (SynthExperiment.TheHolderShinesToTheObliqueAndFront...).
  const Rig& rig = Fly().rig;
  const Camera camera = TrueCameras(rig, 1).cameras[3];
  const Scene scene = MakeScene(FlyGeometry{}, FlyModel(1), AnimalFrame(rig));
  RenderBuffers buffers;
  const cv::Mat image = CameraRenderer(camera, scene, RenderOptions{}).Render(scene.fly, 0, &buffers).image;
  for (int x = 40; x < image.cols - 40; x += 40) {
    const int edge = HolderEdgeRow(image, x);
    ASSERT_GT(edge, 60) << "column " << x;
    const auto brightest = [&](int from, int to) {  // rows [from, to) of column x
      int most = 0;
      for (int y = from; y < to; ++y) most = std::max<int>(most, image.at<unsigned char>(y, x));
      return most;
    };
    double sum = 0.0;
    for (int y = edge - 40; y < edge - 12; ++y) sum += image.at<unsigned char>(y, x);
    const int line = brightest(edge - 8, edge);
    EXPECT_GT(line, sum / 28.0 + 40.0) << "a bright line along the edge, column " << x;
    EXPECT_GT(line, brightest(edge - 60, edge - 12) + 20) << "nothing above it as bright, column " << x;
  }
}

// The scene of camera 1 without the fly, the ball and the holder: an empty background.
Scene EmptyScene() {
  Scene scene = MakeScene(FlyGeometry{}, FlyModel(1), AnimalFrame(Fly().rig));
  scene.ball_radius = 0.0;
  scene.holder_edge = scene.up * 1000.0;  // out of view
  return scene;
}

// Two balls of the body seen by camera 1 over an empty background, without blur or noise: a large
// one and, in front of it towards the camera, a small one whose outline lies over the large one.
class SynthOutline : public ::testing::Test {
 protected:
  SynthOutline() : camera_(TrueCameras(Fly().rig, 1).cameras[1]), scene_(EmptyScene()) {
    towards_camera_ = camera_.Center().normalized();
  }
  Ellipsoid Ball(const Eigen::Vector3d& centre, double radius) const {
    return {centre, Eigen::Matrix3d::Identity() * radius, Part::kAntenna, 0.6};  // no texture but hair
  }
  View Render(const std::vector<Ellipsoid>& balls) {
    scene_.fly.ellipsoids = balls;
    RenderBuffers buffers;
    const View view = CameraRenderer(camera_, scene_, kSharp).Render(scene_.fly, 0, &buffers);
    return {view.image.clone(), view.depth.clone()};
  }
  // The mean grey of `image` over the pixels between fractions `inner` and `outer` of the
  // projected radius of a ball at `centre`.
  double Ring(const cv::Mat& image, const Eigen::Vector3d& centre, double radius, double inner,
              double outer) const {
    const Eigen::Vector2d c = camera_.Project(centre);
    const double pixels = camera_.intrinsics[0] * radius / camera_.WorldToCamera(centre).z();
    double sum = 0.0;
    int count = 0;
    for (int y = 0; y < image.rows; ++y) {
      for (int x = 0; x < image.cols; ++x) {
        const double r = (Eigen::Vector2d(x, y) - c).norm() / pixels;
        if (r >= inner && r < outer) sum += image.at<unsigned char>(y, x), ++count;
      }
    }
    return count > 0 ? sum / count : -1.0;
  }
  // |a - b| / b, averaged over the same ring.
  double RingChange(const cv::Mat& a, const cv::Mat& b, const Eigen::Vector3d& centre, double radius,
                    double inner, double outer) const {
    cv::Mat change;
    cv::absdiff(a, b, change);
    return Ring(change, centre, radius, inner, outer) / Ring(b, centre, radius, inner, outer);
  }
  Camera camera_;
  Scene scene_;
  Eigen::Vector3d towards_camera_;
};

TEST_F(SynthOutline, IsSoftOverTheBackground) {
  const Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  const cv::Mat image = Render({Ball(centre, 0.8)}).image;
  const double inside = Ring(image, centre, 0.8, 0.4, 0.6);
  ASSERT_GT(inside, 100.0);
  // Its outermost pixels let the background show through: a hard outline would be 0.6-0.7 of
  // the grey inside there.
  EXPECT_LT(Ring(image, centre, 0.8, 0.985, 0.998), 0.45 * inside);
  EXPECT_LT(Ring(image, centre, 0.8, 1.01, 1.1), 2.0) << "nothing outside";
}

TEST_F(SynthOutline, HairStandsOutOfTheBody) {
  const Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Ellipsoid thorax = Ball(centre, 0.8);
  thorax.part = Part::kThorax;
  const cv::Mat image = Render({thorax}).image;
  // A fuzz of fine streaks just outside the outline, thinning out within an eighth of the
  // radius, and nothing beyond.
  const double near = Ring(image, centre, 0.8, 1.005, 1.04), far = Ring(image, centre, 0.8, 1.08, 1.12);
  EXPECT_GT(near, 8.0);
  EXPECT_LT(far, 0.5 * near);
  EXPECT_LT(Ring(image, centre, 0.8, 1.13, 1.3), 0.5) << "nothing beyond the hair";
  // Streaks, not an even halo: along a ring just outside the outline, some directions are dark
  // where others are bright.
  const Eigen::Vector2d c = camera_.Project(centre);
  const double pixels = camera_.intrinsics[0] * 0.8 / camera_.WorldToCamera(centre).z();
  double lowest = 255.0, highest = 0.0;
  for (int k = 0; k < 360; ++k) {
    const double a = k * M_PI / 180.0;
    const cv::Point p(static_cast<int>(std::lround(c.x() + 1.02 * pixels * std::cos(a))),
                      static_cast<int>(std::lround(c.y() + 1.02 * pixels * std::sin(a))));
    if (!cv::Rect(0, 0, image.cols, image.rows).contains(p)) continue;
    lowest = std::min(lowest, static_cast<double>(image.at<unsigned char>(p)));
    highest = std::max(highest, static_cast<double>(image.at<unsigned char>(p)));
  }
  EXPECT_LT(lowest, 0.3 * highest);
}

TEST_F(SynthOutline, TheAbdomensHairIsAShortFineFuzz) {
  // The abdomen's outline has a fuzz of its own, fainter and shorter than the thorax's bristling
  // hair, which reaches further out.
  const Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Ellipsoid thorax = Ball(centre, 0.8), abdomen = Ball(centre, 0.8);
  thorax.part = Part::kThorax;
  abdomen.part = Part::kAbdomen;
  const cv::Mat hairy = Render({thorax}).image, fuzzy = Render({abdomen}).image;
  const double fuzz = Ring(fuzzy, centre, 0.8, 1.005, 1.03);
  EXPECT_GT(fuzz, 1.0) << "a fuzz at the outline";
  EXPECT_LT(fuzz, 0.5 * Ring(hairy, centre, 0.8, 1.005, 1.03));
  EXPECT_LT(Ring(fuzzy, centre, 0.8, 1.06, 1.12), 0.2) << "nothing beyond a twentieth of the radius";
  EXPECT_GT(Ring(hairy, centre, 0.8, 1.06, 1.12), 1.0);
}

TEST_F(SynthOutline, MergesIntoThePartBehind) {
  const Eigen::Vector3d back = Eigen::Vector3d::Zero(), front = towards_camera_ * 1.0;
  const View alone = Render({Ball(back, 0.8)});
  const View both = Render({Ball(back, 0.8), Ball(front, 0.3)});
  // The small ball is drawn, nearer than the large one...
  const Eigen::Vector2d middle = camera_.Project(front);
  const cv::Point pixel(static_cast<int>(middle.x()), static_cast<int>(middle.y()));
  EXPECT_LT(both.depth.at<float>(pixel), alone.depth.at<float>(pixel) - 0.4f);  // 0.5 nearer
  // ... and at its outline the large one shows through: a hard outline there, its shading turned
  // away from the camera, would be a dark ring about 30 % below the large ball's grey.
  EXPECT_LT(RingChange(both.image, alone.image, front, 0.3, 0.985, 0.998), 0.18);
}

TEST_F(SynthOutline, HairHidesBehindWhatIsNearer) {
  // A small ball in front of the thorax's outline, between it and the camera: where it covers the
  // hair, the image is the ball's alone.
  Ellipsoid thorax = Ball(Eigen::Vector3d::Zero(), 0.8);
  thorax.part = Part::kThorax;
  const Eigen::Vector3d across = towards_camera_.cross(scene_.up).normalized();
  const Eigen::Vector3d centre = towards_camera_ * 1.0 + across * 0.85;
  const Eigen::Vector2d c = camera_.Project(centre);
  const double pixels = camera_.intrinsics[0] * 0.12 / camera_.WorldToCamera(centre).z();
  const cv::Rect inside(static_cast<int>(c.x() - 0.6 * pixels), static_cast<int>(c.y() - 0.6 * pixels),
                        static_cast<int>(1.2 * pixels), static_cast<int>(1.2 * pixels));
  // Without the ball, hair is drawn there.
  ASSERT_GT(cv::countNonZero(Render({thorax}).image(inside)), 0);
  scene_.ball_centre = centre;
  scene_.ball_radius = 0.12;
  const cv::Mat with = Render({thorax}).image, ball = Render({}).image;
  cv::Mat change;
  cv::absdiff(with(inside), ball(inside), change);
  EXPECT_EQ(cv::countNonZero(change), 0);
}

TEST_F(SynthOutline, TheHoldersReflectionLiesBehindTheFlyNotOverIt) {
  // Camera 1, where the holder mirrors the fly: a ball drawn over the holder, above its edge, and
  // a second, larger, as far below the edge, whose reflection falls where the first is. The first
  // ball's middle is as grey with the second as without it (132; the reflection shows only where
  // the fly is not: added over the fly, it made it 174), while beside it, over the holder, the
  // reflection shows (29 without the second ball, 64 with it).
  scene_ = MakeScene(FlyGeometry{}, FlyModel(1), AnimalFrame(Fly().rig));
  scene_.ball_radius = 0.0;
  const Eigen::Vector3d above = scene_.holder_edge + 0.4 * scene_.up;
  const Eigen::Vector3d below = scene_.holder_edge - 0.4 * scene_.up;
  const Eigen::Vector2d middle = camera_.Project(above);
  const auto grey = [&](const cv::Mat& image) {
    return cv::mean(
        image(cv::Rect(static_cast<int>(middle.x()) - 2, static_cast<int>(middle.y()) - 2, 5, 5)))[0];
  };
  const View alone = Render({Ball(above, 0.15)}), both = Render({Ball(above, 0.15), Ball(below, 0.35)});
  ASSERT_GT(grey(alone.image), 60.0);
  EXPECT_NEAR(grey(both.image), grey(alone.image), 0.5);
  const Eigen::Vector3d across = (below - above).cross(towards_camera_).normalized();
  const Eigen::Vector2d beside = camera_.Project(above + 0.27 * across);
  const cv::Rect holder(static_cast<int>(beside.x()) - 2, static_cast<int>(beside.y()) - 2, 5, 5);
  EXPECT_GT(cv::mean(both.image(holder))[0], cv::mean(alone.image(holder))[0] + 10.0);
}

TEST_F(SynthOutline, TheEyeFadesIntoTheHead) {
  // A compound eye bulging from the head shows no outline: at its rim it fades into the head
  // behind it over most of its face, where another part of the body keeps its face opaque.
  const Eigen::Vector3d back = Eigen::Vector3d::Zero(), front = towards_camera_ * 1.0;
  const View alone = Render({Ball(back, 0.8)});
  Ellipsoid eye = Ball(front, 0.3), part = Ball(front, 0.3);
  eye.part = Part::kEye;
  const double eye_rim = RingChange(Render({Ball(back, 0.8), eye}).image, alone.image, front, 0.3, 0.9, 0.99);
  const double part_rim =
      RingChange(Render({Ball(back, 0.8), part}).image, alone.image, front, 0.3, 0.9, 0.99);
  EXPECT_LT(eye_rim, 0.6 * part_rim);
  EXPECT_LT(eye_rim, 0.12);
}

TEST(SynthHolder, MirrorsTheFlyAboveIt) {
  // Camera 1 sees the fly from the side, where the holder is dark but for the fly's reflection:
  // in the sample, the 40 rows above the holder's edge over the fly are grey 80-100 in camera 1
  // and 35-67 in camera 5, against 0-45 to the sides.
  const Rig& rig = Fly().rig;
  const Camera camera = TrueCameras(rig, 1).cameras[1];
  const FlyModel fly(1);
  RenderBuffers buffers;
  const Scene empty = MakeScene(FlyGeometry{}, fly, AnimalFrame(rig));
  const CameraRenderer renderer(camera, empty, RenderOptions{});
  const auto render = [&](const FlyGeometry& body) {
    const Scene scene = MakeScene(body, fly, AnimalFrame(rig));
    return CameraRenderer(camera, scene, RenderOptions{}).Render(scene.fly, 0, &buffers).image.clone();
  };
  const cv::Mat with = render(fly.Geometry(StandingPose())), without = render(FlyGeometry{});
  const int over = static_cast<int>(camera.Project(empty.holder_edge).x());
  const auto band = [&](const cv::Mat& image, int x0) {  // 20 rows above the edge, 40 columns
    const int edge = HolderEdgeRow(renderer, x0 + 20);
    return cv::mean(image(cv::Rect(x0, edge - 25, 40, 20)))[0];
  };
  EXPECT_GT(band(with, over - 20), band(without, over - 20) + 30.0) << "over the fly";
  // (Behind the abdomen the edge climbs too near the image's top for the band.)
  EXPECT_NEAR(band(with, camera.width - 50), band(without, camera.width - 50), 2.0)
      << "at the image's right edge, ahead of the fly, far from it";
}

TEST(SynthHolder, ItsHighlightsAreBrokenUpByCracksAndFibres) {
  // The sample's oblique cameras see the lights mirrored in the holder as saturated bands broken
  // up by the dark cracks and streaks of the glue film they lie on, not as smooth glows. The
  // holder alone (no fly, no sensor noise) in cameras 0, 2, 4 and 6: where a 15 px box blur of the
  // image is above grey 180, the image departs from that blur by a mean of more than 7.5 levels
  // (9.8 here; the smooth bands of 01772f1 give 5.1; the sample's top 70 rows, with their noise,
  // 4.7-26 in these cameras, 7.6 over all four).
  const Rig& rig = Fly().rig;
  const CameraGroup cameras = TrueCameras(rig, 1);
  const Scene scene = MakeScene(FlyGeometry{}, FlyModel(1), AnimalFrame(rig));
  RenderBuffers buffers;
  double departure = 0.0;
  int pixels = 0;
  for (const int c : {0, 2, 4, 6}) {
    const CameraRenderer renderer(cameras.cameras[c], scene, RenderOptions{.noise = {.amount = 0.0}});
    cv::Mat image, blurred;
    renderer.Render(scene.fly, 0, &buffers).image.convertTo(image, CV_32F);
    cv::blur(image, blurred, cv::Size(15, 15));
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x)
        if (y + 8 < renderer.Holder().edge[x] && blurred.at<float>(y, x) > 180.0f) {
          departure += std::abs(image.at<float>(y, x) - blurred.at<float>(y, x));
          ++pixels;
        }
  }
  ASSERT_GT(pixels, 5000);
  EXPECT_GT(departure / pixels, 7.5);
}

TEST(SynthRender, ReusedBuffersRenderAsFreshOnes) {
  // Buffers restore only what their last render changed when it was the same renderer's. A
  // walking fly's frames, and a frame without it, rendered one after another in the same
  // buffers by camera 1, then camera 5, then camera 1 again (its renderer made anew), each
  // compared with a render into fresh buffers: image and depth the same, byte for byte.
  const Rig& rig = Fly().rig;
  const FlyModel fly(6);
  const BodyFrame body = AnimalFrame(rig);
  std::vector<FlyGeometry> frames;
  for (const FlyPose& pose : GeneratePoses(PlanBehaviour(Behaviour::kForward, 4, rig.fps, 6), rig.fps, 6))
    frames.push_back(MakeScene(fly.Geometry(pose), fly, body).fly);
  frames.insert(frames.begin() + 2, FlyGeometry{});
  const Scene still = MakeScene(fly.Geometry(StandingPose()), fly, body);
  const CameraGroup cameras = TrueCameras(rig, 6);
  RenderBuffers reused;
  for (const int c : {1, 5, 1}) {
    const CameraRenderer renderer(cameras.cameras[c], still, RenderOptions{});
    for (std::size_t f = 0; f < frames.size(); ++f) {
      RenderBuffers fresh;
      const View expected = renderer.Render(frames[f], f, &fresh);
      const View view = renderer.Render(frames[f], f, &reused);
      ASSERT_EQ(cv::norm(view.image, expected.image, cv::NORM_INF), 0.0) << "camera " << c << ", frame " << f;
      const cv::Mat same = view.depth == expected.depth;
      ASSERT_EQ(cv::countNonZero(same), same.total()) << "camera " << c << ", frame " << f;
      // What the next render restores: the fly's part of the image, not the whole of it.
      if (frames[f].ellipsoids.empty()) {
        EXPECT_TRUE(reused.dirty.empty()) << "camera " << c << ", frame " << f;
      } else {
        EXPECT_GT(reused.dirty.area(), 0) << "camera " << c << ", frame " << f;
        EXPECT_LT(reused.dirty.area(), view.image.total()) << "camera " << c << ", frame " << f;
      }
    }
  }
}

TEST(SynthRender, TheThoraxShadedOnceRendersAsShadedPerFrame) {
  // A renderer shades its scene's thorax once; a frame whose thorax is that one uses it. Made
  // from a scene without a fly (and without defocus, which focuses on the scene's thorax), a
  // renderer shades it in every frame: the images must be the same, byte for byte.
  const Rig& rig = Fly().rig;
  const FlyModel fly(4);
  const FlyGeometry on_ball = fly.Geometry(fly.OnBall(StandingPose()));  // its abdomen lowered
  const RenderOptions options{.defocus_px_per_unit = 0.0, .max_defocus_px = 0.0};
  for (const int c : {1, 3}) {
    const Camera camera = TrueCameras(rig, 4).cameras[c];
    const Scene with_fly = MakeScene(fly.Geometry(StandingPose()), fly, AnimalFrame(rig));
    const Scene without = MakeScene(FlyGeometry{}, fly, AnimalFrame(rig));
    const FlyGeometry frame = MakeScene(on_ball, fly, AnimalFrame(rig)).fly;
    RenderBuffers a, b;
    const cv::Mat once = CameraRenderer(camera, with_fly, options).Render(frame, 9, &a).image;
    const cv::Mat each = CameraRenderer(camera, without, options).Render(frame, 9, &b).image;
    EXPECT_EQ(cv::norm(once, each, cv::NORM_INF), 0.0) << "camera " << c;
    EXPECT_GT(cv::countNonZero(once > 120), 5000) << "camera " << c << ": the body is drawn";
    // A scene whose thorax is not the frame's (moved by a hundredth of a unit) must not lend
    // the frame its shading.
    Scene moved = with_fly;
    for (Ellipsoid& e : moved.fly.ellipsoids)
      if (e.part == Part::kThorax) e.centre.x() += 0.01;
    RenderBuffers m;
    const cv::Mat other = CameraRenderer(camera, moved, options).Render(frame, 9, &m).image;
    EXPECT_EQ(cv::norm(other, each, cv::NORM_INF), 0.0) << "camera " << c << ": another thorax";
  }
}

TEST(SynthBall, ItsOutlineFadesIntoTheBlack) {
  // The foam's loose grain at the ball's outline: seen from the side, without blur or noise,
  // the ball's crest rises from black over a few pixels, not in one step (the sample's side
  // views show no edge sharper than its optics make). Down every fifth column from the black
  // under the holder to the crest: the steepest step is under half the grey 12 px inside the
  // ball (0.21 here; 0.89 with the edge cut hard).
  const Rig& rig = Fly().rig;
  const Camera camera = TrueCameras(rig, 3).cameras[1];
  const FlyModel fly(3);
  const Scene scene = MakeScene(FlyGeometry{}, fly, AnimalFrame(rig));
  RenderBuffers buffers;
  const CameraRenderer renderer(camera, scene, kSharp);
  const cv::Mat image = renderer.Render(scene.fly, 0, &buffers).image;
  std::vector<double> share;
  for (int x = 100; x < image.cols - 100; x += 5) {
    int y = FirstRowBelowHolder(renderer, x);
    while (y < image.rows && image.at<unsigned char>(y, x) == 0) ++y;
    if (y + 12 >= image.rows) continue;
    int step = 0;
    for (int k = y - 1; k < y + 12; ++k)
      step = std::max(step, image.at<unsigned char>(k + 1, x) - image.at<unsigned char>(k, x));
    share.push_back(static_cast<double>(step) / image.at<unsigned char>(y + 12, x));
  }
  ASSERT_GE(share.size(), 50u);
  EXPECT_LT(Median(share), 0.5);
}

// A standing fly (seed 3) as camera 1 sees it from the side, without sensor noise.
struct StandingFlyFromTheSide {
  StandingFlyFromTheSide()
      : camera(TrueCameras(Fly().rig, 3).cameras[1]),
        fly(3),
        scene(MakeScene(fly.Geometry(StandingPose()), fly, AnimalFrame(Fly().rig))),
        renderer(camera, scene, RenderOptions{.noise = {.amount = 0.0}}),
        image(renderer.Render(scene.fly, 0, &buffers).image.clone()) {}
  Camera camera;
  FlyModel fly;
  Scene scene;
  CameraRenderer renderer;
  RenderBuffers buffers;
  cv::Mat image;
};

TEST(SynthRender, TheThoraxIsAsPaleAsTheEyeWhereTheyMeet) {
  // The sample's side views show the head merging into the thorax under the holder: no darker
  // band between them (camera 1: 130-133 on the thorax's front, 136-142 on the head). Here,
  // camera 1 without noise, from the eye's middle back across its rim onto the thorax's front:
  // nowhere below 0.79 of the eye's middle (0.81: 110 of 135; with the thorax's front as dark as
  // the rest of it, 0.76, 103).
  const StandingFlyFromTheSide view;
  const Eigen::Vector3d at_camera = view.camera.Center();
  const Ellipsoid* eye = nullptr;  // the one facing the camera
  for (const Ellipsoid& e : view.scene.fly.ellipsoids)
    if (e.part == Part::kEye && (!eye || (e.centre - at_camera).norm() < (eye->centre - at_camera).norm()))
      eye = &e;
  ASSERT_NE(eye, nullptr);
  const auto grey = [&](double t) {  // t: 0 the eye's middle, 1 its back rim
    const Eigen::Vector2d p = view.camera.Project(eye->centre - t * eye->axes.col(0));
    return cv::mean(view.image(cv::Rect(static_cast<int>(p.x()) - 1, static_cast<int>(p.y()) - 2, 3, 5)))[0];
  };
  double lowest = 255.0;
  for (double t = 0.7; t <= 1.31; t += 0.05) lowest = std::min(lowest, grey(t));
  EXPECT_GT(lowest, 0.79 * grey(0.0));
}

TEST(SynthRender, TheSideViewsUpperOutlineRisesFromBlackAtItsEdge) {
  // The sample's side cameras see the fly's upper outline as a translucent body under sharp optics:
  // black right up to the edge, then a steep rise and a ramp of a few pixels (its median profile in
  // camera 1: 3 3 1 3 13 14 28 39 47 63 ...). Down every fifth column over the fly (its body or a
  // leg, not the ball's crest, nor where it touches the holder), from the black below the holder to
  // the first pixel above grey 25, without sensor noise (which adds to the steps): three pixels
  // before it the grey is still near black (no halo of blur; 6 here), and the steepest step is at
  // least 15 levels a pixel (16). With the optics and depth of field of 2528186, 1.5 px and 3 px a
  // unit, this scene gives 11 and 14.
  StandingFlyFromTheSide view;
  const CameraRenderer& renderer = view.renderer;
  const cv::Mat& image = view.image;
  const cv::Mat without = renderer.Render(FlyGeometry{}, 0, &view.buffers).image;  // holder and ball
  const auto grey = [&](int x, int y) { return static_cast<int>(image.at<unsigned char>(y, x)); };
  std::vector<double> before, steepest;
  for (int x = 150; x < image.cols - 210; x += 5) {
    const int below_holder = FirstRowBelowHolder(renderer, x);
    int y = below_holder;
    while (y < image.rows && grey(x, y) < 25) ++y;
    if (y < below_holder + 3) continue;  // no black between: the body touches the holder
    if (y + 15 >= image.rows || grey(x, y + 14) < 90) continue;  // not into the body
    if (without.at<unsigned char>(y + 2, x) >= 25) continue;     // the ball's crest
    before.push_back(grey(x, y - 3));
    int step = 0;
    for (int k = y - 6; k < y + 14; ++k) step = std::max(step, grey(x, k + 1) - grey(x, k));
    steepest.push_back(step);
  }
  ASSERT_GE(before.size(), 20u);
  EXPECT_LT(Median(before), 8.5);
  EXPECT_GE(Median(steepest), 15.0);
}

TEST(SynthRender, TheBodyIsDarkerAlongItsBackThanTowardsItsBelly) {
  // Lit a little from above and by the bright ball from below, the body is darkest along its
  // back and brightest two thirds of the way down, as in the sample's side views (camera 1: 99
  // of 255 a fifth of the way down, 121 at two thirds; bench/synth_realism.py). Down every fourth
  // column of a standing fly in camera 1, without sensor noise, the run above grey 40 that starts
  // below the holder and is the body's (60-200 px): the median grey a fifth of the way down is
  // at least 8 levels below the median at two thirds (114 and 127 here; with the light from
  // above of 01772f1, 132 and 123).
  const StandingFlyFromTheSide view;
  const cv::Mat& image = view.image;
  std::vector<double> back, belly;
  for (int x = 0; x < image.cols; x += 4) {
    int y = HolderEdgeRow(view.renderer, x);
    while (y < image.rows && image.at<unsigned char>(y, x) <= 40) ++y;
    int end = y;
    while (end < image.rows && image.at<unsigned char>(end, x) > 40) ++end;
    if (end - y < 60 || end - y > 200) continue;
    back.push_back(image.at<unsigned char>(y + (end - y) / 5, x));
    belly.push_back(image.at<unsigned char>(y + 2 * (end - y) / 3, x));
  }
  ASSERT_GE(back.size(), 30u);
  EXPECT_GE(Median(belly) - Median(back), 8.0);
}

TEST(SynthRender, TheFrontCoxaeAreTheBrightestOfTheLegs) {
  // In the sample the front legs' coxae are the fly's brightest parts (the 95th percentile of the
  // grey in a 25 px box around a coxa's middle: 171 of 255 for the front legs, 149 for the middle
  // and hind ones; bench/synth_realism.py). A standing fly from the side (camera 1, its right
  // side): the box around the right front coxa is at least 25 levels brighter than the one
  // around the right middle coxa (184 and 145 here; 156 and 145 with the front coxae as pale as
  // the others, as before).
  const StandingFlyFromTheSide view;
  const BodyFrame body = AnimalFrame(Fly().rig);
  std::map<std::string, Eigen::Vector3d> at;
  for (const auto& [name, p] : view.fly.Keypoints(StandingPose())) at[name] = body.ToWorld(p);
  const auto brightness = [&](const std::string& leg) {
    const Eigen::Vector2d middle =
        view.camera.Project(0.5 * (at.at(leg + "_body_coxa") + at.at(leg + "_coxa_femur")));
    const cv::Rect box =
        cv::Rect(static_cast<int>(middle.x()) - 12, static_cast<int>(middle.y()) - 12, 25, 25) &
        cv::Rect(0, 0, view.image.cols, view.image.rows);
    std::vector<double> grey;
    for (int y = box.y; y < box.y + box.height; ++y)
      for (int x = box.x; x < box.x + box.width; ++x) grey.push_back(view.image.at<unsigned char>(y, x));
    EXPECT_FALSE(grey.empty()) << leg << "'s coxa outside the image";
    if (grey.empty()) return 0.0;
    std::sort(grey.begin(), grey.end());
    return grey[grey.size() * 95 / 100];
  };
  EXPECT_GE(brightness("RF"), brightness("RM") + 25.0);
}

TEST(SynthRender, TheThoraxsSideShowsItsPleuralSutures) {
  // The thorax alone, seen from the side by the camera that looks most nearly along the body's
  // left-right axis. Along the suture that runs from the wing's base down to between the fore
  // and middle coxae, the surface is darker than on the plates to either side of it; higher up
  // the side, where no suture runs, a line is as grey as either side of it.
  const Rig& rig = Fly().rig;
  const FlyModel fly(3);
  FlyGeometry thorax_only;
  for (const Ellipsoid& e : fly.Geometry(StandingPose()).ellipsoids)
    if (e.part == Part::kThorax) thorax_only.ellipsoids.push_back(e);
  ASSERT_EQ(thorax_only.ellipsoids.size(), 1u);
  Scene scene = EmptyScene();
  scene.fly = MakeScene(thorax_only, fly, AnimalFrame(rig)).fly;
  const Ellipsoid& thorax = scene.fly.ellipsoids[0];
  const Eigen::Vector3d right = thorax.axes.col(1).normalized();
  const CameraGroup cameras = TrueCameras(rig, 3);
  const Camera* side = &cameras.cameras[0];
  for (const Camera& c : cameras.cameras)
    if (std::abs((c.Center() - thorax.centre).normalized().dot(right)) >
        std::abs((side->Center() - thorax.centre).normalized().dot(right)))
      side = &c;
  const double facing = (side->Center() - thorax.centre).dot(right) > 0.0 ? 1.0 : -1.0;
  RenderBuffers buffers;
  const cv::Mat image = CameraRenderer(*side, scene, kSharp).Render(scene.fly, 0, &buffers).image;
  // The mean grey, over points along a line of the surface's unit coordinates (x forward, z up,
  // on the side facing the camera), of the points offset from it by `offset` across it.
  const auto along = [&](const Eigen::Vector2d& from, const Eigen::Vector2d& to, double offset) {
    const Eigen::Vector2d across = Eigen::Vector2d(to.y() - from.y(), from.x() - to.x()).normalized();
    double sum = 0.0;
    int count = 0;
    for (double f = 0.2; f <= 0.8; f += 0.02) {
      const Eigen::Vector2d q = from + f * (to - from) + offset * across;
      const double y = std::sqrt(std::max(0.0, 1.0 - q.squaredNorm()));
      const Eigen::Vector2d pixel =
          side->Project(thorax.centre + thorax.axes * Eigen::Vector3d(q.x(), facing * y, q.y()));
      sum += image.at<unsigned char>(static_cast<int>(std::lround(pixel.y())),
                                     static_cast<int>(std::lround(pixel.x())));
      ++count;
    }
    return sum / count;
  };
  const Eigen::Vector2d wing_base(-0.20, 0.38), between_coxae(0.17, -0.16);
  const double groove = along(wing_base, between_coxae, 0.0);
  const double plates =
      0.5 * (along(wing_base, between_coxae, -0.15) + along(wing_base, between_coxae, 0.15));
  ASSERT_GT(plates, 60.0) << "camera " << side->id << " sees the thorax's side";
  EXPECT_LT(groove, 0.9 * plates) << "camera " << side->id;
  // Higher up the side, where no suture runs, no such groove: the comparison is not biased.
  const Eigen::Vector2d front(0.45, 0.75), rear(-0.45, 0.75);
  EXPECT_GT(along(front, rear, 0.0), 0.95 * 0.5 * (along(front, rear, -0.1) + along(front, rear, 0.1)));
}

// A limb of two segments, or a segment alone, seen by camera 1 over an empty background, without
// blur or noise.
class SynthLimb : public ::testing::Test {
 protected:
  SynthLimb() : camera_(TrueCameras(Fly().rig, 1).cameras[1]), scene_(EmptyScene()) {
    // Across the camera's view, level.
    across_ = camera_.Center().normalized().cross(scene_.up).normalized();
  }
  cv::Mat Render(const std::vector<Capsule>& segments) {
    scene_.fly.capsules = segments;
    RenderBuffers buffers;
    return CameraRenderer(camera_, scene_, kSharp).Render(scene_.fly, 0, &buffers).image.clone();
  }
  // The projected radius at a point of the scene of a sphere of `radius` there.
  double Pixels(const Eigen::Vector3d& p, double radius) const {
    return camera_.intrinsics[0] * radius / camera_.WorldToCamera(p).z();
  }
  // The width of what is drawn (grey above 5) across the projected segment a-b at fraction f.
  double Width(const cv::Mat& image, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double f) const {
    const Eigen::Vector2d pa = camera_.Project(a), pb = camera_.Project(b);
    const Eigen::Vector2d centre = pa + f * (pb - pa), axis = (pb - pa).normalized();
    const Eigen::Vector2d normal(-axis.y(), axis.x());
    int drawn = 0;
    for (double s = -60.0; s <= 60.0; s += 0.25) {
      const Eigen::Vector2d p = centre + s * normal;
      drawn += image.at<unsigned char>(static_cast<int>(std::lround(p.y())),
                                       static_cast<int>(std::lround(p.x()))) > 5;
    }
    return drawn * 0.25;
  }
  Camera camera_;
  Scene scene_;
  Eigen::Vector3d across_;
};

TEST_F(SynthLimb, TapersFromItsProximalEnd) {
  const Eigen::Vector3d a = -0.6 * across_, b = 0.6 * across_;
  const cv::Mat image = Render({{a, b, 0.08, Part::kLeg, 0.6, 1.0, 0.5}});
  // The radius falls from 0.08 at a to 0.04 at b: 0.07 a quarter along, 0.05 three quarters.
  for (const double f : {0.25, 0.75}) {
    const Eigen::Vector3d p = a + f * (b - a);
    EXPECT_NEAR(Width(image, a, b, f), 2.0 * Pixels(p, 0.08 * (1.0 - 0.5 * f)), 1.5) << "at " << f;
  }
  // An untapered one is as wide at both places.
  const cv::Mat straight = Render({{a, b, 0.08, Part::kLeg, 0.6}});
  EXPECT_NEAR(Width(straight, a, b, 0.25), Width(straight, a, b, 0.75), 1.0);
}

TEST_F(SynthLimb, IsMottledAlongItsLength) {
  // The cuticle's hair: along a leg's core, which faces the camera everywhere, its grey varies.
  const Eigen::Vector3d a = -0.6 * across_, b = 0.6 * across_;
  const cv::Mat image = Render({{a, b, 0.05, Part::kLeg, 0.6}});
  const Eigen::Vector2d pa = camera_.Project(a), pb = camera_.Project(b);
  double lowest = 255.0, highest = 0.0;
  for (double f = 0.1; f <= 0.9; f += 0.01) {
    const Eigen::Vector2d p = pa + f * (pb - pa);
    const double grey =
        image.at<unsigned char>(static_cast<int>(std::lround(p.y())), static_cast<int>(std::lround(p.x())));
    lowest = std::min(lowest, grey), highest = std::max(highest, grey);
  }
  ASSERT_GT(lowest, 100.0);
  EXPECT_GT(highest - lowest, 0.08 * highest);
  EXPECT_LT(highest - lowest, 0.3 * highest) << "a mottle, not blotches";
}

TEST_F(SynthLimb, ATarsusShowsItsTarsomeres) {
  // Along a tarsus's core the joints between its tarsomeres are darker than their middles: the
  // first joint 42 % of the way along, the next 62 %; the middles between them and the next at
  // 52 % and 69 % (here 0.83 and 0.80 of their grey). A leg segment without them shows no such
  // dip (the mottle alone: 0.97 and 0.94).
  const Eigen::Vector3d a = -0.6 * across_, b = 0.6 * across_;
  Capsule tarsus{a, b, 0.05, Part::kLeg, 0.6};
  const auto grey = [&](const cv::Mat& image, double f) {
    const Eigen::Vector2d p = camera_.Project(a + f * (b - a));
    return static_cast<double>(
        image.at<unsigned char>(static_cast<int>(std::lround(p.y())), static_cast<int>(std::lround(p.x()))));
  };
  const cv::Mat plain = Render({tarsus});
  tarsus.tarsomeres = true;
  const cv::Mat segmented = Render({tarsus});
  for (const auto& [joint, middle] : {std::pair(0.42, 0.52), std::pair(0.62, 0.69)}) {
    EXPECT_LT(grey(segmented, joint), 0.87 * grey(segmented, middle)) << "joint at " << joint;
    EXPECT_GT(grey(plain, joint), 0.9 * grey(plain, middle)) << "no joint at " << joint;
  }
}

TEST_F(SynthLimb, ALobeRoundsOffFromItsMiddle) {
  // A front coxa, drawn as a lobe, dims gradually from its axis: at 0.6 of its projected radius
  // from it the grey is 0.62 of the axis's (|cos|^2 = 0.64 there). A thin segment keeps its
  // grey until near its outline (0.91 there): on a coxa, that read as a flat pale slab.
  const Eigen::Vector3d a = -0.6 * across_, b = 0.6 * across_;
  Capsule coxa{a, b, 0.10, Part::kLeg, 0.6};
  const Eigen::Vector2d pa = camera_.Project(a), pb = camera_.Project(b);
  const Eigen::Vector2d axis = (pb - pa).normalized(), normal(-axis.y(), axis.x());
  // The mean grey along the segment's middle fifth at `offset` projected radii from its axis.
  const auto grey = [&](const cv::Mat& image, double offset) {
    double sum = 0.0;
    int n = 0;
    for (double f = 0.4; f <= 0.6; f += 0.01, ++n) {
      const Eigen::Vector3d p = a + f * (b - a);
      const Eigen::Vector2d q = camera_.Project(p) + offset * Pixels(p, coxa.radius) * normal;
      sum +=
          image.at<unsigned char>(static_cast<int>(std::lround(q.y())), static_cast<int>(std::lround(q.x())));
    }
    return sum / n;
  };
  const cv::Mat plain = Render({coxa});
  coxa.lobe = true;
  const cv::Mat lobe = Render({coxa});
  ASSERT_GT(grey(lobe, 0.0), 100.0);
  EXPECT_NEAR(grey(lobe, 0.0), grey(plain, 0.0), 3.0) << "as bright on its axis";
  for (const double side : {-0.6, 0.6}) {
    EXPECT_LT(grey(lobe, side), 0.75 * grey(lobe, 0.0)) << "side " << side;
    EXPECT_GT(grey(plain, side), 0.85 * grey(plain, 0.0)) << "side " << side;
  }
}

TEST_F(SynthLimb, ItsJointsShowNoBrightKnob) {
  // A femur and a tibia bent at the knee; drawn as one limb, the knee is nowhere brighter than
  // where one of them alone would draw it. Drawn as two separate capsules, their translucent
  // rims add up over the background there.
  const Eigen::Vector3d hip = -0.5 * across_, knee = Eigen::Vector3d::Zero();
  const Eigen::Vector3d foot = knee + 0.5 * (0.5 * across_ - 0.866 * scene_.up);
  const Capsule femur{hip, knee, 0.064, Part::kLeg, 0.58, 1.0, 0.78, 0};
  const Capsule tibia{knee, foot, 0.040, Part::kLeg, 0.49, 1.0, 0.85, 0};
  cv::Mat alone;
  cv::max(Render({femur}), Render({tibia}), alone);
  const auto brighter = [&](const cv::Mat& image) {
    cv::Mat excess;
    cv::subtract(image, alone, excess);  // saturates at 0
    double most = 0.0;
    cv::minMaxLoc(excess, nullptr, &most);
    return most;
  };
  EXPECT_LE(brighter(Render({femur, tibia})), 1.0);
  Capsule femur_apart = femur, tibia_apart = tibia;
  femur_apart.limb = tibia_apart.limb = -1;
  EXPECT_GT(brighter(Render({femur_apart, tibia_apart})), 8.0) << "the knob the test guards against";
}

TEST_F(SynthLimb, ABristleThinnerThanAPixelIsAnUnbrokenFaintLine) {
  // A bristle a quarter of a pixel in radius, slanted across the view. Each pixel its axis
  // crosses is drawn (it is widened to 1.5 px, as opaque as the share of that it covers), and
  // the grey it adds in all is what its true width would add.
  const Eigen::Vector3d a = -0.4 * across_, b = 0.4 * across_ + 0.15 * scene_.up;
  const double radius = 0.25 / Pixels(a, 1.0);
  scene_.fly.bristles = {{a, b, radius, Part::kBristle, 0.3, 0.7}};
  const cv::Mat image = Render({});
  const Eigen::Vector2d pa = camera_.Project(a), pb = camera_.Project(b);
  const double length = (pb - pa).norm();
  int gaps = 0;
  for (double s = 2.0; s < length - 2.0; s += 0.5) {
    const Eigen::Vector2d p = pa + s / length * (pb - pa);
    gaps += image.at<unsigned char>(static_cast<int>(std::lround(p.y())),
                                    static_cast<int>(std::lround(p.x()))) == 0;
  }
  EXPECT_EQ(gaps, 0);
  double most = 0.0;
  cv::minMaxLoc(image, nullptr, &most);
  EXPECT_LT(most, 0.3 * 0.7 * 255.0 / 2.0) << "faint: a third of the drawn width is covered";
  const double ink = cv::sum(image)[0], expected = 0.3 * 0.7 * 255.0 * 2.0 * 0.25 * length;
  EXPECT_NEAR(ink, expected, 0.2 * expected);
  // Tapering to 0.4 of its radius, it adds about half as much grey over its last fifth as over
  // its first: (1 - 0.6 x 0.9) / (1 - 0.6 x 0.1).
  scene_.fly.bristles[0].taper = 0.4;
  const cv::Mat tapered = Render({});
  double first = 0.0, last = 0.0;
  const Eigen::Vector2d along = (pb - pa) / length;
  for (int y = 0; y < tapered.rows; ++y) {
    for (int x = 0; x < tapered.cols; ++x) {
      const double s = (Eigen::Vector2d(x, y) - pa).dot(along) / length;
      if (s < 0.2) first += tapered.at<unsigned char>(y, x);
      if (s > 0.8) last += tapered.at<unsigned char>(y, x);
    }
  }
  ASSERT_GT(first, 0.0);
  EXPECT_NEAR(last / first, 0.46 / 0.94, 0.12);
}

}  // namespace
}  // namespace df3d::synth
