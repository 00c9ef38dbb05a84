#include "df3d/util/progress.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace df3d {
namespace {

TEST(FormatProgress, ShowsBarCountRateAndEta) {
  EXPECT_EQ(FormatProgress("pose2d", 25, 100, 5.0, 10), "pose2d [##........] 25/100  5.00/s  ETA 0:15");
  EXPECT_EQ(FormatProgress("pose2d", 100, 100, 4.0, 4), "pose2d [####] 100/100  25/s  in 0:04");
  EXPECT_EQ(FormatProgress("x", 0, 10, 0.0, 0), "x 0/10");
  EXPECT_EQ(FormatProgress("x", 1, 7201, 1.0, 0), "x 1/7201  1.00/s  ETA 2:00:00");
}

TEST(ProgressBar, DrawsOnATerminalStreamAndEndsWithTheFinalCount) {
  std::FILE* stream = std::tmpfile();
  ASSERT_NE(stream, nullptr);
  {
    ProgressOptions options;
    options.mode = ProgressOptions::Mode::kBar;
    options.bar_interval_s = 0.0;
    ProgressBar bar("frames", 8, options, stream);
    std::vector<std::thread> workers;
    for (int t = 0; t < 4; ++t) workers.emplace_back([&bar] { bar.Advance(2); });
    for (auto& worker : workers) worker.join();
  }
  std::rewind(stream);
  std::string text(4096, '\0');
  text.resize(std::fread(text.data(), 1, text.size(), stream));
  std::fclose(stream);
  EXPECT_NE(text.find("\rframes ["), std::string::npos);
  EXPECT_NE(text.find("8/8"), std::string::npos);
  EXPECT_EQ(text.back(), '\n');
}

}  // namespace
}  // namespace df3d
