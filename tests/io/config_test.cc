#include "df3d/io/config.h"

#include <gtest/gtest.h>

#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {

void ExpectError(const std::function<void()>& f, const std::string& expected) {
  try {
    f();
    ADD_FAILURE() << "expected an InputError containing: " << expected;
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
  }
}

TEST(Config, DefaultsThenFileThenFlags) {
  Config config;
  EXPECT_EQ(config.String("experiment.rig"), "rig_deepfly3d.toml");
  EXPECT_EQ(config.Double("progress.line_interval_s"), 10.0);

  testing::TempDir dir;
  testing::WriteFile(dir / "mine.toml", "[log]\nlevel = \"debug\"\n[progress]\nline_interval_s = 2\n");
  config.MergeFile(dir / "mine.toml");
  EXPECT_EQ(config.String("log.level"), "debug");
  EXPECT_EQ(config.Double("progress.line_interval_s"), 2.0) << "an integer where a float is expected is fine";

  config.Set("log.level=warn");  // bare text for a string key
  config.Set("experiment.rig = \"x.toml\"");
  config.Set("progress.line_interval_s=0.5");
  EXPECT_EQ(config.String("log.level"), "warn");
  EXPECT_EQ(config.String("experiment.rig"), "x.toml");
  EXPECT_EQ(config.Double("progress.line_interval_s"), 0.5);
  ASSERT_EQ(config.sources().size(), 5u);
  EXPECT_EQ(config.sources()[0], "defaults");
}

TEST(Config, EffectiveConfigIsWrittenAndReadsBack) {
  Config config;
  config.Set("progress.line_interval_s=3.25");
  testing::TempDir dir;
  config.Write(dir / "df3d" / "config.toml");
  const std::string text = ReadTextFile(dir / "df3d" / "config.toml");
  EXPECT_NE(text.find("--set progress.line_interval_s=3.25"), std::string::npos) << text;
  Config again;
  again.MergeFile(dir / "df3d" / "config.toml");
  EXPECT_EQ(again.Double("progress.line_interval_s"), 3.25);
}

TEST(Config, TyposAndWrongTypesAreErrors) {
  testing::TempDir dir;
  testing::WriteFile(dir / "typo.toml", "[progress]\nline_intervall_s = 2.0\n");
  ExpectError([&] { Config().MergeFile(dir / "typo.toml"); }, "unknown key 'progress.line_intervall_s'");
  testing::WriteFile(dir / "type.toml", "[log]\nlevel = 3\n");
  ExpectError([&] { Config().MergeFile(dir / "type.toml"); }, "key 'log.level' must be a string");
  testing::WriteFile(dir / "syntax.toml", "[log\nlevel = \"x\"\n");
  ExpectError([&] { Config().MergeFile(dir / "syntax.toml"); }, "syntax.toml:1");
  ExpectError([] { Config().Set("progress.line_interval_s=fast"); }, "not a TOML value");
  ExpectError([] { Config().Set("nothing"); }, "expected section.key=value");
  ExpectError([] { Config().Set("calibrate.huber=20"); }, "unknown key 'calibrate.huber'");
  ExpectError([] { Config().Set("calibrate.rounds=many"); }, "not a TOML value");
}

}  // namespace
}  // namespace df3d
