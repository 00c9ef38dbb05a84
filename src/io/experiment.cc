#include "df3d/io/experiment.h"

#include <algorithm>
#include <map>
#include <optional>
#include <set>

#include "capture_record.h"
#include "df3d/io/image_header.h"
#include "df3d/util/error.h"
#include "df3d/util/parse.h"
#include "video_source.h"

namespace df3d {
namespace fs = std::filesystem;
namespace {

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

struct ParsedName {
  int camera = -1;
  int frame = -1;  // -1 for a video
};

// camera_{c}_img_{i}.{jpg,jpeg,png} or camera_{c}.{mp4,avi}; nullopt for anything else.
std::optional<ParsedName> ParseFrameFileName(const fs::path& path) {
  const std::string stem = path.stem().string();
  const std::string extension = Lower(path.extension().string());
  const bool image = extension == ".jpg" || extension == ".jpeg" || extension == ".png";
  const bool video = extension == ".mp4" || extension == ".avi";
  if ((!image && !video) || stem.rfind("camera_", 0) != 0) return std::nullopt;
  const std::string rest = stem.substr(7);
  const std::size_t img = rest.find("_img_");
  const auto is_number = [](const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
  };
  ParsedName parsed;
  if (image && img != std::string::npos) {
    const std::string camera = rest.substr(0, img), frame = rest.substr(img + 5);
    if (!is_number(camera) || !is_number(frame)) return std::nullopt;
    parsed.camera = static_cast<int>(*ParseInt(camera));
    parsed.frame = static_cast<int>(*ParseInt(frame));
    return parsed;
  }
  if (video && is_number(rest)) {
    parsed.camera = static_cast<int>(*ParseInt(rest));
    return parsed;
  }
  return std::nullopt;
}

std::string IdList(const std::set<int>& ids) {
  std::string text;
  for (const int id : ids) text += (text.empty() ? "" : " ") + std::to_string(id);
  return text.empty() ? "none" : text;
}

void DiscoverImages(Experiment& e, const Rig& rig, const std::map<int, std::map<int, fs::path>>& images,
                    const DiscoverOptions& options) {
  std::set<int> frames;
  for (const auto& [camera, files] : images) {
    for (const auto& [frame, file] : files) frames.insert(frame);
  }
  e.first_frame = *frames.begin();
  e.num_frames = *frames.rbegin() - e.first_frame + 1;
  for (int frame = e.first_frame; frame < e.first_frame + e.num_frames; ++frame) {
    if (frames.count(frame) == 0) {
      ThrowInputError("{}: frame {} is missing from every camera (frames {}..{} must all be there)",
                      e.images_dir().string(), frame, e.first_frame, e.first_frame + e.num_frames - 1);
    }
  }
  for (const auto& rig_camera : rig.cameras) {
    const auto& files = images.at(rig_camera.id);
    std::vector<fs::path> row;
    for (int frame = e.first_frame; frame < e.first_frame + e.num_frames; ++frame) {
      const auto it = files.find(frame);
      if (it == files.end()) {
        const int missing = e.num_frames - static_cast<int>(files.size());
        ThrowInputError(
            "{}: camera {} has no frame {} (expected camera_{}_img_{}.jpg or .png, as "
            "other cameras have){}",
            e.images_dir().string(), rig_camera.id, frame, rig_camera.id, frame,
            missing > 1 ? fmt::format("; camera {} misses {} frames in all", rig_camera.id, missing) : "");
      }
      row.push_back(it->second);
    }
    e.image_files.push_back(std::move(row));
  }
  // Image sizes: every camera's must equal the first image's, and the rig's.
  for (std::size_t c = 0; c < e.image_files.size(); ++c) {
    const std::size_t checked = options.check_every_image ? e.image_files[c].size() : 1;
    for (std::size_t i = 0; i < checked; ++i) {
      const fs::path& file = e.image_files[c][i];
      const int frame = e.first_frame + static_cast<int>(i);
      const auto size = ReadImageSize(file);
      if (!size) {
        ThrowInputError("{} (camera {}, frame {}): not a readable JPEG or PNG image", file.string(),
                        e.camera_ids[c], frame);
      }
      if (e.width == 0) {
        e.width = size->width;
        e.height = size->height;
      } else if (size->width != e.width || size->height != e.height) {
        ThrowInputError(
            "{} (camera {}, frame {}) is {}x{}, but camera {} frame {} is {}x{} (every image "
            "must have the same size)",
            file.string(), e.camera_ids[c], frame, size->width, size->height, e.camera_ids[0], e.first_frame,
            e.width, e.height);
      }
    }
  }
}

// `captured`: the frames every video holds in order (capture.json), if df3d capture made them.
void DiscoverVideos(Experiment& e, const Rig& rig, const std::map<int, fs::path>& videos,
                    std::optional<int> captured) {
  int reference_camera = -1;
  bool trimmed = false;
  for (const auto& rig_camera : rig.cameras) {
    const fs::path& file = videos.at(rig_camera.id);
    io_internal::VideoInfo info = io_internal::ProbeVideo(file, rig_camera.id);
    e.videos.push_back(file);
    if (captured) {
      if (info.frames < *captured) {
        ThrowInputError("{} (camera {}) has {} frames, but capture.json says it recorded {}", file.string(),
                        rig_camera.id, info.frames, *captured);
      }
      trimmed = trimmed || info.frames > *captured;
      info.frames = *captured;
    }
    if (reference_camera < 0) {
      reference_camera = rig_camera.id;
      e.num_frames = info.frames;
      e.width = info.width;
      e.height = info.height;
      continue;
    }
    if (info.frames != e.num_frames) {
      ThrowInputError(
          "{} (camera {}) has {} frames, but camera {} has {} (every camera must have the same frames)",
          file.string(), rig_camera.id, info.frames, reference_camera, e.num_frames);
    }
    if (info.width != e.width || info.height != e.height) {
      ThrowInputError("{} (camera {}) is {}x{}, but camera {} is {}x{}", file.string(), rig_camera.id,
                      info.width, info.height, reference_camera, e.width, e.height);
    }
  }
  if (trimmed) {
    e.notes.push_back(fmt::format(
        "capture.json: the trial ended early; the {} frames every camera has are used", e.num_frames));
  }
}

}  // namespace

Experiment DiscoverExperiment(const fs::path& root, const Rig& rig, const DiscoverOptions& options) {
  Experiment e;
  e.root = root;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) ThrowInputError("{}: no such experiment folder", root.string());
  if (!fs::is_directory(e.images_dir(), ec)) {
    ThrowInputError(
        "{}: no images/ folder (expected {} holding camera_{{c}}_img_{{i}}.jpg or camera_{{c}}.mp4)",
        root.string(), e.images_dir().string());
  }
  std::map<int, std::map<int, fs::path>> images;
  std::map<int, fs::path> videos;
  for (fs::directory_iterator it(e.images_dir(), ec), end; !ec && it != end; it.increment(ec)) {
    const auto parsed = ParseFrameFileName(it->path());
    if (!parsed || !it->is_regular_file(ec)) continue;
    if (parsed->frame < 0) {
      if (!videos.emplace(parsed->camera, it->path()).second) {
        ThrowInputError("{}: two videos for camera {} ({} and {})", e.images_dir().string(), parsed->camera,
                        videos[parsed->camera].filename().string(), it->path().filename().string());
      }
      continue;
    }
    const auto [existing, inserted] = images[parsed->camera].emplace(parsed->frame, it->path());
    if (!inserted) {
      ThrowInputError("{}: camera {} frame {} is given twice ({} and {})", e.images_dir().string(),
                      parsed->camera, parsed->frame, existing->second.filename().string(),
                      it->path().filename().string());
    }
  }
  if (ec) ThrowInputError("{}: cannot list: {}", e.images_dir().string(), ec.message());
  // A trial that df3d capture stopped early: the frames that every camera has.
  const std::optional<int> captured = io_internal::UsableCaptureFrames(root);
  if (captured) {
    for (auto& [camera, files] : images) {
      for (auto it = files.begin(); it != files.end();)
        it = it->first >= *captured ? files.erase(it) : std::next(it);
    }
  }

  e.source = images.empty() ? FrameSourceKind::kVideos : FrameSourceKind::kImages;
  if (images.empty() && videos.empty()) {
    ThrowInputError("{}: no camera_{{c}}_img_{{i}}.jpg|png images or camera_{{c}}.mp4|avi videos",
                    e.images_dir().string());
  }
  if (!images.empty() && !videos.empty()) {
    e.notes.push_back("images/ also holds videos; the images are used");
  }
  std::set<int> found;
  if (e.source == FrameSourceKind::kImages) {
    for (const auto& [camera, files] : images) found.insert(camera);
  } else {
    for (const auto& [camera, file] : videos) found.insert(camera);
  }
  const std::vector<int> rig_ids = rig.CameraIds();
  for (const int camera : found) {
    if (rig.CameraIndex(camera) < 0) {
      ThrowInputError("{}: camera {} is not a camera of rig '{}' (its cameras: {})", e.images_dir().string(),
                      camera, rig.name, IdList({rig_ids.begin(), rig_ids.end()}));
    }
  }
  for (const int camera : rig_ids) {
    if (found.count(camera) == 0) {
      ThrowInputError("{}: camera {} of rig '{}' has no {} (expected {}; found cameras {})",
                      e.images_dir().string(), camera, rig.name,
                      e.source == FrameSourceKind::kImages ? "images" : "video",
                      e.source == FrameSourceKind::kImages ? fmt::format("camera_{}_img_{{i}}.jpg", camera)
                                                           : fmt::format("camera_{}.mp4", camera),
                      IdList(found));
    }
  }
  e.camera_ids = rig_ids;
  if (e.source == FrameSourceKind::kImages) {
    DiscoverImages(e, rig, images, options);
  } else {
    DiscoverVideos(e, rig, videos, captured);
  }
  if (options.require_rig_size && (e.width != rig.image_width || e.height != rig.image_height)) {
    ThrowInputError("{}: images are {}x{}, but rig '{}' expects {}x{} (its image_size)",
                    e.images_dir().string(), e.width, e.height, rig.name, rig.image_width, rig.image_height);
  }
  return e;
}

}  // namespace df3d
