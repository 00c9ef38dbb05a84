// The skeleton and rig of configs/, as df3d loads them.
#include <gtest/gtest.h>

#include "df3d/io/config_files.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {

TEST(BuiltinRig, DeepFly3DRigAndFlySkeleton) {
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  EXPECT_EQ(setup.rig.num_cameras(), 7);
  EXPECT_EQ(setup.rig.CameraIds(), (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(setup.rig.image_width, 960);
  EXPECT_EQ(setup.rig.image_height, 480);
  EXPECT_TRUE(setup.rig.cameras[4].mirrored);
  EXPECT_FALSE(setup.rig.cameras[3].mirrored);

  const Skeleton& s = setup.skeleton;
  ASSERT_EQ(s.num_joints(), 38);
  EXPECT_EQ(s.joint_name(0), "RF_body_coxa");
  EXPECT_EQ(s.joint_name(14), "RH_tarsus_tip");
  EXPECT_EQ(s.joint_name(18), "R_stripe_3");
  EXPECT_EQ(s.joint_name(19), "LF_body_coxa");
  EXPECT_EQ(s.joint_name(37), "L_stripe_3");
  // 6 legs x 4 bones + 2 x 2 stripe bones + antenna-antenna.
  EXPECT_EQ(s.bones().size(), 6u * 4u + 2u * 2u + 1u);
  for (int j = 0; j < 19; ++j) {
    EXPECT_EQ(s.mirror()[j], j + 19);
    EXPECT_EQ(s.mirror()[j + 19], j);
  }

  // Visibility as the sample's detections show it: cameras 0,1 see 0-18, 2 sees 0-14,
  // 4 sees 19-33, 5,6 see 19-37; camera 3 sees both front legs and antennae.
  const VisibilityMask& v = setup.visible;
  for (int j = 0; j < 38; ++j) {
    const bool right = j < 19, left = !right, leg = (j % 19) < 15;
    EXPECT_EQ(v(0, j), right);
    EXPECT_EQ(v(1, j), right);
    EXPECT_EQ(v(2, j), right && leg);
    EXPECT_EQ(v(4, j), left && leg);
    EXPECT_EQ(v(5, j), left);
    EXPECT_EQ(v(6, j), left);
    EXPECT_EQ(v(3, j), (j % 19) < 5 || j % 19 == 15) << s.joint_name(j);
  }
}

TEST(RigFile, AnotherRigIsAFileNotARebuild) {
  testing::TempDir dir;
  testing::WriteFile(dir / "skel.toml", R"(name = "two"
joints = ["a", "b"]
[[limb]]
name = "ab"
joints = ["a", "b"]
)");
  testing::WriteFile(dir / "rig.toml", R"(name = "pair"
skeleton = "skel.toml"
image_size = [640, 480]
fps = 30
[[camera]]
id = 5
sees = ["ab"]
[[camera]]
id = 2
sees = ["ab"]
)");
  const RigSetup setup = LoadRigSetup((dir / "rig.toml").string());
  EXPECT_EQ(setup.rig.CameraIds(), (std::vector<int>{2, 5}));
  EXPECT_EQ(setup.skeleton.num_joints(), 2);
  EXPECT_EQ(setup.skeleton.bones().size(), 1u);
  EXPECT_TRUE(setup.visible.all());
}

void ExpectRigError(const std::string& rig_text, const std::string& expected) {
  testing::TempDir dir;
  testing::WriteFile(dir / "rig.toml", rig_text);
  try {
    LoadRigSetup((dir / "rig.toml").string());
    FAIL() << "expected an InputError containing: " << expected;
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
  }
}

TEST(RigFile, MalformedRigsNameTheKey) {
  const std::string head = "name = \"r\"\nskeleton = \"skeleton_fly.toml\"\nfps = 100\n";
  ExpectRigError(head + "[[camera]]\nid = 0\nsees = [\"RF\"]\n[[camera]]\nid = 1\nsees = [\"RF\"]\n",
                 "key 'image_size' is missing");
  ExpectRigError(head + "image_size = [960]\n", "key 'image_size'");
  ExpectRigError(head +
                     "image_size = [960, 480]\n[[camera]]\nid = 0\nsees = [\"RF\"]\n[[camera]]\nid = 0\nsees "
                     "= [\"RF\"]\n",
                 "camera id 0 is listed twice");
  ExpectRigError(head +
                     "image_size = [960, 480]\n[[camera]]\nid = 0\nsees = [\"XX\"]\n[[camera]]\nid = 1\nsees "
                     "= [\"RF\"]\n",
                 "camera 0 sees limb 'XX'");
  ExpectRigError(head + "image_size = [960, 480\n", "rig.toml:4");
}

TEST(SkeletonFile, UnknownJointInALimbIsNamed) {
  testing::TempDir dir;
  testing::WriteFile(dir / "skel.toml",
                     "name = \"s\"\njoints = [\"a\"]\n[[limb]]\nname = \"l\"\njoints = [\"a\", \"zz\"]\n");
  try {
    ParseSkeleton(ResolveConfig((dir / "skel.toml").string()));
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("joint 'zz'"), std::string::npos) << error.what();
  }
}

TEST(ResolveConfig, MissingFileListsTheBuiltins) {
  try {
    ResolveConfig("no_such_rig.toml");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("rig_deepfly3d.toml"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace df3d
