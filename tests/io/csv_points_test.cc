// points2d.csv, points3d.csv and angles.csv: round trips and every malformed input.
#include <gtest/gtest.h>

#include <cmath>

#include "df3d/io/angles.h"
#include "df3d/io/config_files.h"
#include "df3d/io/csv.h"
#include "df3d/io/points2d.h"
#include "df3d/io/points3d.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {

const RigSetup& Fly() {
  static const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  return setup;
}

// Runs `read` and checks that it throws an InputError whose message contains every `parts`.
template <typename F>
void ExpectInputError(F read, std::initializer_list<std::string> parts) {
  try {
    read();
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& error) {
    for (const auto& part : parts) {
      EXPECT_NE(std::string(error.what()).find(part), std::string::npos)
          << "message '" << error.what() << "' lacks '" << part << "'";
    }
  }
}

TEST(Points2D, RoundTripIsExactAndSorted) {
  testing::TempDir dir;
  std::vector<Detection2D> rows = {
      {3, 1, 37, 100.125, 200.5, 0.75}, {0, 6, 0, 1.0 / 3.0, 479.0, 1e-7}, {0, 2, 5, 959.999, 0.0, 1.0}};
  WritePoints2D(dir / "points2d.csv", rows, Fly().skeleton);
  const auto back = ReadPoints2D(dir / "points2d.csv", Fly().skeleton);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[0].camera, 2);
  EXPECT_EQ(back[1].camera, 6);
  EXPECT_EQ(back[1].x, 1.0 / 3.0) << "doubles read back exactly";
  EXPECT_EQ(back[2].joint, 37);
  EXPECT_EQ(back[2].score, 0.75);
  EXPECT_EQ(ReadTextFile(dir / "points2d.csv").substr(0, 29), "frame,camera,joint,x,y,score\n");
}

TEST(Points2D, ReadsTheRealSample) {
  DF3D_REQUIRE_SAMPLE(sample);
  Points2DReadOptions options;
  options.rig = &Fly().rig;
  const auto rows = ReadPoints2D(sample / "points2d.csv", Fly().skeleton, options);
  EXPECT_EQ(rows.size(), 1590u);
  for (const auto& d : rows) {
    EXPECT_NE(d.camera, 3) << "the sample has no camera-3 detections";
    EXPECT_TRUE(Fly().visible(Fly().rig.CameraIndex(d.camera), d.joint));
  }
}

TEST(Points2D, MalformedInputsNameFileLineAndWhat) {
  testing::TempDir dir;
  const auto path = dir / "p.csv";
  const std::string header = "frame,camera,joint,x,y,score\n";
  const auto check = [&](const std::string& text, std::initializer_list<std::string> parts) {
    testing::WriteFile(path, text);
    ExpectInputError([&] { ReadPoints2D(path, Fly().skeleton, {&Fly().rig}); }, parts);
  };
  check(header + "0,0,RF_body_coxa,1,2,0.5\n0,0,RF_coxa_femur,1", {"p.csv:3", "4 fields", "header has 6"});
  check(header + "0,0,RF_body_coxa,NaN,2,0.5\n", {"p.csv:2", "column 'x'", "finite"});
  check(header + "0,0,RF_knee,1,2,0.5\n", {"p.csv:2", "unknown joint 'RF_knee'"});
  check(header + "0,9,RF_body_coxa,1,2,0.5\n", {"p.csv:2", "camera 9", "rig 'deepfly3d'"});
  check(header + "x,0,RF_body_coxa,1,2,0.5\n", {"p.csv:2", "column 'frame'", "integer"});
  check(header + "-1,0,RF_body_coxa,1,2,0.5\n", {"p.csv:2", "negative"});
  check("frame,camera,joint,x,y\n", {"p.csv:1", "no column 'score'"});
  check(header + "0,0,RF_body_coxa,1,2,0.5\n0,0,RF_body_coxa,3,4,0.5\n",
        {"p.csv:3", "already given on line 2"});
  check("", {"empty file"});
}

TEST(Points2D, ExtraColumnsAndQuotedFieldsAreAccepted) {
  testing::TempDir dir;
  testing::WriteFile(dir / "p.csv",
                     "frame,camera,joint,x,y,score,visible\r\n0,1,\"LH_tarsus_tip\",5,6,0.9,1\r\n\r\n");
  const auto rows = ReadPoints2D(dir / "p.csv", Fly().skeleton);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(Fly().skeleton.joint_name(rows[0].joint), "LH_tarsus_tip");
}

TEST(Csv, FieldsWithCommasAndQuotesReadBackAsWritten) {
  const std::vector<std::string> texts = {"plain", "data/MDN, fly 1", "say \"hi\"", ""};
  EXPECT_EQ(CsvField("plain"), "plain");
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
  std::string line;
  for (const std::string& t : texts) line += (line.empty() ? "" : ",") + CsvField(t);
  testing::TempDir dir;
  testing::WriteFile(dir / "t.csv", "a,b,c,d\n" + line + "\n");
  CsvReader csv(dir / "t.csv");
  ASSERT_TRUE(csv.Next());
  for (int c = 0; c < 4; ++c) EXPECT_EQ(csv.Field(c), texts[c]);
}

TEST(Points3D, RoundTripKeepsNaNAndTheAniposeHeader) {
  testing::TempDir dir;
  Points3D points = Points3D::Unknown(3, 38);
  points.fnum = {10, 11, 12};
  points.SetPosition(0, 0, {0.125, -1.5, 2.0});
  points.error(0, 0) = 0.5;
  points.ncams(0, 0) = 3;
  points.score(0, 0) = 0.9;
  points.SetPosition(2, 37, {1.0 / 3.0, 0.0, -7.0});
  points.ncams(2, 37) = 2;
  WritePoints3D(dir / "points3d.csv", points, Fly().skeleton);
  const std::string text = ReadTextFile(dir / "points3d.csv");
  EXPECT_EQ(text.rfind("RF_body_coxa_x,RF_body_coxa_y,RF_body_coxa_z,RF_body_coxa_error,"
                       "RF_body_coxa_ncams,RF_body_coxa_score,RF_coxa_femur_x",
                       0),
            0u);
  EXPECT_NE(text.find("L_stripe_3_score,fnum\n"), std::string::npos);

  const Points3D back = ReadPoints3D(dir / "points3d.csv", Fly().skeleton);
  EXPECT_EQ(back.fnum, points.fnum);
  EXPECT_EQ(back.Position(0, 0), points.Position(0, 0));
  EXPECT_EQ(back.z(2, 37), -7.0);
  EXPECT_EQ(back.x(2, 37), 1.0 / 3.0);
  EXPECT_EQ(back.ncams(0, 0), 3);
  EXPECT_EQ(back.error(0, 0), 0.5);
  EXPECT_TRUE(std::isnan(back.x(1, 5)));
  EXPECT_EQ(back.ncams(1, 5), 0);
}

TEST(Points3D, AniposeExtraColumnsAreIgnoredAndUnknownJointsRejected) {
  testing::TempDir dir;
  std::string header, row;
  for (const auto& joint : Fly().skeleton.joint_names()) {
    header += joint + "_x," + joint + "_y," + joint + "_z,";
    row += "1,2,3,";
  }
  testing::WriteFile(dir / "ok.csv", header + "M_00,center_0,fnum\n" + row + "1,0,4\n");
  const Points3D points = ReadPoints3D(dir / "ok.csv", Fly().skeleton);
  EXPECT_EQ(points.fnum, std::vector<int>{4});
  EXPECT_EQ(points.z(0, 20), 3.0);
  EXPECT_TRUE(std::isnan(points.error(0, 20)));

  testing::WriteFile(dir / "bad.csv", header + "wing_x,fnum\n" + row + "1,4\n");
  ExpectInputError([&] { ReadPoints3D(dir / "bad.csv", Fly().skeleton); },
                   {"bad.csv:1", "unknown joint 'wing'"});
  testing::WriteFile(dir / "missing.csv", "RF_body_coxa_x,fnum\n1,0\n");
  ExpectInputError([&] { ReadPoints3D(dir / "missing.csv", Fly().skeleton); },
                   {"no column 'RF_body_coxa_y'"});
  testing::WriteFile(dir / "text.csv", header + "fnum\n" + row.substr(0, row.size() - 2) + "x,0\n");
  ExpectInputError([&] { ReadPoints3D(dir / "text.csv", Fly().skeleton); },
                   {"text.csv:2", "L_stripe_3_z", "a number"});
}

TEST(Angles, RoundTrip) {
  testing::TempDir dir;
  Angles angles;
  angles.names = {"RF_coxa_pitch", "RF_femur_tibia"};
  angles.fnum = {0, 1};
  angles.values.resize(2, 2);
  angles.values << 12.5, std::nan(""), -3.0, 179.9;
  WriteAngles(dir / "angles.csv", angles);
  EXPECT_EQ(ReadTextFile(dir / "angles.csv"), "RF_coxa_pitch,RF_femur_tibia,fnum\n12.5,NaN,0\n-3,179.9,1\n");
  const Angles back = ReadAngles(dir / "angles.csv");
  EXPECT_EQ(back.names, angles.names);
  EXPECT_EQ(back.fnum, angles.fnum);
  EXPECT_EQ(back.values(1, 1), 179.9);
  EXPECT_TRUE(std::isnan(back.values(0, 1)));
  testing::WriteFile(dir / "bad.csv", "a,a,fnum\n1,2,0\n");
  ExpectInputError([&] { ReadAngles(dir / "bad.csv"); }, {"bad.csv:1", "repeated"});
}

}  // namespace
}  // namespace df3d
